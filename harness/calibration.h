#pragma once
// True and believed calibration. The true parameters come from the model; the believed
// ones, which perception and control use, are the true ones perturbed by seeded noise.

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "config/flag_alias.h"
#include "geometry/calibration.h"

namespace servobench {

class World;
struct RigInfo;

/// Standard deviations of the calibration errors (zero-mean Gaussian). A real rig's
/// errors have two parts: how the whole rig sits on the hand (one rotation and offset
/// for both cameras: hand-eye) and how each camera sits in the rig (which also skews the
/// stereo geometry); the baseline scales both cameras' offsets from E together.
struct CalibrationNoise {
  double focal_rel = 0;         // focal length, relative (0.05 = 5%), per camera (Fu = Fv)
  double principal_px = 0;      // u0, v0
  double baseline_rel = 0;      // the distance between the optical centres
  double rotation_deg = 0;      // each camera in the rig, about a random axis
  double translation_mm = 0;    // each camera in the rig, per axis
  double rig_rotation_deg = 0;  // the whole rig on the hand, about a random axis
  double rig_translation_mm = 0;// the whole rig on the hand, per axis

  template <typename V>
  void Describe(V& v) {
    v("focal_rel", focal_rel, "σ of each camera's focal length error, relative (0.05 = 5%); [0, 0.5]");
    v("principal_px", principal_px, "σ of each camera's principal point error (u0, v0), px; [0, 100]");
    v("baseline_rel", baseline_rel, "σ of the baseline error, relative; [0, 0.5]");
    v("rotation_deg", rotation_deg, "σ of each camera's rotation in the rig, about a random axis, deg; [0, 30]");
    v("translation_mm", translation_mm, "σ of each camera's offset in the rig, per axis, mm; [0, 100]");
    v("rig_rotation_deg", rig_rotation_deg, "σ of the whole rig's rotation on the hand, about a random axis, deg; [0, 30]");
    v("rig_translation_mm", rig_translation_mm, "σ of the whole rig's offset on the hand, per axis, mm; [0, 100]");
  }
  bool IsZero() const;
};

/// Named presets: "exact" (no error) and "coarse" (nominal values only, as in Cervera et
/// al.: no calibration done, every parameter read off data sheets and drawings:
/// focal 2%, principal point 2 px, baseline 2%, each camera 0.3° and 1 mm in the rig,
/// the rig 1.5° and 3 mm on the hand).
CalibrationNoise CalibrationPreset(const std::string& name);   // throws ConfigError
std::vector<std::string> CalibrationPresetNames();

/// A preset name, or "name=value,..." with the fields of CalibrationNoise, optionally
/// starting from a preset: "coarse,rig_rotation_deg=0". Throws ConfigError.
CalibrationNoise ParseCalibrationNoise(const std::string& spec);

/// --calibration PRESET[,FIELD=VALUE,...]: scenario_params.calibration and its noise, for
/// the scenarios that take a believed calibration (pliers, dots, free_camera).
FlagAlias CalibrationFlag();

/// The rig's true calibration in the world's current state: intrinsics from fovy and
/// the image size, X_EC from the camera and end-effector site poses.
StereoCalibration TrueCalibration(const World& world, const RigInfo& rig,
                                  const std::string& end_effector_site, int width, int height);

/// A calibration as records carry it: per camera fu, fv, u0, v0, p_EC, r_EC; the baseline.
nlohmann::json CalibrationToJson(const StereoCalibration& calibration);

/// The believed calibration: truth perturbed by noise drawn from seed.
StereoCalibration PerturbCalibration(const StereoCalibration& truth, const CalibrationNoise& noise,
                                     uint64_t seed);

/// A scenario's summary label for its calibration noise: the noise's name and, where the
/// name is a preset's, how the noise differs from it ("calibration=coarse[focal_rel=0.04]").
std::string CalibrationLabel(const std::string& name, const CalibrationNoise& noise);

/// The sweep-spec axis "calibration": a list of preset names or {name, preset, noise
/// fields}; each entry becomes a patch {calibration: name, calibration_noise: {...}} of
/// the scenario's parameters. Throws ConfigError with the entry's path.
std::vector<nlohmann::json> ExpandCalibrationAxis(const nlohmann::json& value, const std::string& path);

}  // namespace servobench
