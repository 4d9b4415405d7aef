#include "harness/calibration.h"

#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

#include "config/config_error.h"
#include "config/json_archive.h"
#include "geometry/spatial.h"
#include "harness/camera.h"
#include "harness/scenes.h"
#include "harness/world.h"

namespace servobench {

bool CalibrationNoise::IsZero() const {
  return focal_rel == 0 && principal_px == 0 && baseline_rel == 0 && rotation_deg == 0 &&
         translation_mm == 0 && rig_rotation_deg == 0 && rig_translation_mm == 0;
}

CalibrationNoise CalibrationPreset(const std::string& name) {
  if (name == "exact") return {};
  if (name == "coarse") return {0.02, 2.0, 0.02, 0.3, 1.0, 1.5, 3.0};
  throw ConfigError("unknown calibration preset '" + name + "' (known: exact, coarse)");
}

std::vector<std::string> CalibrationPresetNames() { return {"exact", "coarse"}; }

CalibrationNoise ParseCalibrationNoise(const std::string& spec) {
  CalibrationNoise noise;
  std::stringstream in(spec);
  std::string item;
  bool first = true;
  while (std::getline(in, item, ',')) {
    const size_t eq = item.find('=');
    if (eq == std::string::npos) {
      if (!first) throw ConfigError("calibration '" + spec + "': a preset may only come first");
      noise = CalibrationPreset(item);
    } else {
      const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
      double* field = key == "focal_rel"            ? &noise.focal_rel
                      : key == "principal_px"       ? &noise.principal_px
                      : key == "baseline_rel"       ? &noise.baseline_rel
                      : key == "rotation_deg"       ? &noise.rotation_deg
                      : key == "translation_mm"     ? &noise.translation_mm
                      : key == "rig_rotation_deg"   ? &noise.rig_rotation_deg
                      : key == "rig_translation_mm" ? &noise.rig_translation_mm
                                                    : nullptr;
      if (!field) {
        throw ConfigError("calibration: unknown field '" + key +
                                    "' (known: focal_rel, principal_px, baseline_rel, "
                                    "rotation_deg, translation_mm, rig_rotation_deg, "
                                    "rig_translation_mm)");
      }
      size_t used = 0;
      try {
        *field = std::stod(value, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != value.size()) {
        throw ConfigError("calibration: '" + value + "' for " + key + " is not a number");
      }
    }
    first = false;
  }
  ValidateConfig(noise);
  return noise;
}

StereoCalibration TrueCalibration(const World& world, const RigInfo& rig,
                                  const std::string& end_effector_site, int width, int height) {
  const Eigen::Isometry3d X_WE = world.SitePose(world.SiteId(end_effector_site));
  StereoCalibration cal;
  const std::string names[2] = {rig.left_camera, rig.right_camera};
  for (int c = 0; c < 2; ++c) {
    const CameraModel camera = ReadCamera(world, names[c], width, height);
    cal.camera[c].intrinsics = camera.intrinsics;
    cal.camera[c].X_EC = X_WE.inverse() * camera.X_WC;
  }
  return cal;
}

StereoCalibration PerturbCalibration(const StereoCalibration& truth, const CalibrationNoise& noise,
                                     uint64_t seed) {
  ValidateConfig(noise);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, 1);
  auto random_rotation = [&](double sigma_deg) {
    const Eigen::Vector3d axis(n(rng), n(rng), n(rng));
    const double angle = sigma_deg * M_PI / 180 * n(rng);
    return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  };
  StereoCalibration cal = truth;
  const double baseline_scale = 1 + noise.baseline_rel * n(rng);
  // the rig on the hand: X_EC ← X_E'E · X_EC for one error X_E'E shared by both cameras
  Eigen::Isometry3d rig_error = Eigen::Isometry3d::Identity();
  rig_error.linear() = random_rotation(noise.rig_rotation_deg);
  rig_error.translation() = 1e-3 * noise.rig_translation_mm * Eigen::Vector3d(n(rng), n(rng), n(rng));
  for (int c = 0; c < 2; ++c) {
    PinholeIntrinsics& k = cal.camera[c].intrinsics;
    // the lens's focal length is the nominal unknown; square pixels are a data-sheet fact
    const double focal_scale = 1 + noise.focal_rel * n(rng);
    k.fu *= focal_scale;
    k.fv *= focal_scale;
    k.u0 += noise.principal_px * n(rng);
    k.v0 += noise.principal_px * n(rng);
    Eigen::Isometry3d& X_EC = cal.camera[c].X_EC;
    X_EC.linear() = random_rotation(noise.rotation_deg) * X_EC.linear();
    X_EC.translation() *= baseline_scale;
    X_EC.translation() += 1e-3 * noise.translation_mm * Eigen::Vector3d(n(rng), n(rng), n(rng));
    X_EC = rig_error * X_EC;
  }
  return cal;
}

namespace {
nlohmann::json ToVector(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
}  // namespace

nlohmann::json CalibrationToJson(const StereoCalibration& cal) {
  nlohmann::json out;
  const char* names[2] = {"left", "right"};
  for (int c = 0; c < 2; ++c) {
    const PinholeIntrinsics& k = cal.camera[c].intrinsics;
    const Eigen::Isometry3d& X = cal.camera[c].X_EC;
    out[names[c]] = {{"fu", k.fu}, {"fv", k.fv}, {"u0", k.u0}, {"v0", k.v0},
                     {"p_EC", ToVector(X.translation())},
                     {"r_EC", ToVector(Eigen::AngleAxisd(X.linear()).axis() *
                                     Eigen::AngleAxisd(X.linear()).angle())}};
  }
  out["baseline_m"] = cal.baseline();
  return out;
}

std::string CalibrationLabel(const std::string& name, const CalibrationNoise& noise) {
  std::string label = "calibration=" + name;
  bool preset = false;
  for (const std::string& known : CalibrationPresetNames()) preset |= known == name;
  if (preset) {
    const std::string differing = DifferingFields(ToJson(noise), ToJson(CalibrationPreset(name)));
    if (!differing.empty()) label += "[" + differing + "]";
  }
  return label;
}

std::vector<nlohmann::json> ExpandCalibrationAxis(const nlohmann::json& j, const std::string& path) {
  using Json = nlohmann::json;
  if (!j.is_array()) throw ConfigError(path + ": expected a list");
  if (j.empty()) throw ConfigError(path + ": empty list: nothing to sweep");
  std::vector<Json> out;
  for (size_t i = 0; i < j.size(); ++i) {
    const std::string p = path + "[" + std::to_string(i) + "]";
    std::string name = "custom";
    CalibrationNoise noise;
    if (j[i].is_string()) {
      name = j[i].get<std::string>();
      try {
        noise = CalibrationPreset(name);
      } catch (const ConfigError& e) {
        throw ConfigError(p + ": " + e.what());
      }
    } else {
      if (!j[i].is_object()) throw ConfigError(p + ": expected a preset name or an object");
      Json fields = j[i];
      if (fields.contains("preset")) {
        if (!fields["preset"].is_string()) throw ConfigError(p + ".preset: expected a string");
        name = fields["preset"].get<std::string>();
        try {
          noise = CalibrationPreset(name);
        } catch (const ConfigError& e) {
          throw ConfigError(p + ".preset: " + e.what());
        }
        fields.erase("preset");
      }
      if (fields.contains("name")) {
        if (!fields["name"].is_string()) throw ConfigError(p + ".name: expected a string");
        name = fields["name"].get<std::string>();
        fields.erase("name");
      }
      FromJson(fields, p, &noise);
    }
    out.push_back({{"calibration", name}, {"calibration_noise", ToJson(noise)}});
  }
  return out;
}

FlagAlias CalibrationFlag() {
  FlagAlias f{"--calibration", "the believed calibration: coarse | exact | PRESET,FIELD=VALUE,...", 1, nullptr};
  f.apply = [](const std::vector<std::string>& v, Json* config) {
    Json& params = (*config)["scenario_params"];
    params["calibration"] = v[0];
    params["calibration_noise"] = ToJson(ParseCalibrationNoise(v[0]));
  };
  return f;
}

}  // namespace servobench
