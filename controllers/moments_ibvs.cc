#include "controllers/moments_ibvs.h"

#include <cmath>
#include <stdexcept>

#include <unsupported/Eigen/AutoDiff>

#include "controllers/point_ibvs.h"
#include "controllers/registry.h"
#include "geometry/spatial.h"

namespace servobench {

namespace {

// the ten moments the features take, i + j ≤ 3, in the order of RegionMomentInteraction
constexpr int kMomentOrder[10][2] = {{0, 0}, {1, 0}, {0, 1}, {2, 0}, {1, 1}, {0, 2}, {3, 0}, {2, 1}, {1, 2}, {0, 3}};
constexpr double kBinomial[5][5] = {{1}, {1, 1}, {1, 2, 1}, {1, 3, 3, 1}, {1, 4, 6, 4, 1}};

template <typename T>
T Power(const T& x, int n) {
  T r = T(1.0);
  for (int i = 0; i < n; ++i) r = r * x;
  return r;
}

// the centred moments mu[p][q] (p + q ≤ 3) of raw moments m[i][j], for any scalar
template <typename T>
void CentredOfRaw(const T (&m)[4][4], T (&mu)[4][4]) {
  const T xg = m[1][0] / m[0][0], yg = m[0][1] / m[0][0];
  for (int p = 0; p <= 3; ++p) {
    for (int q = 0; p + q <= 3; ++q) {
      mu[p][q] = T(0.0);
      for (int k = 0; k <= p; ++k) {
        for (int l = 0; l <= q; ++l) {
          mu[p][q] += kBinomial[p][k] * kBinomial[q][l] * Power(T(-xg), p - k) * Power(T(-yg), q - l) * m[k][l];
        }
      }
    }
  }
}

// the third-order centred moments (μ30, μ21, μ12, μ03) of a view turned by φ in its image
// (x' = x cos φ − y sin φ, y' = x sin φ + y cos φ)
void TurnedThirdOrder(const double (&mu)[4][4], double phi, double (&turned)[4]) {
  const double c = std::cos(phi), s = std::sin(phi);
  for (int p = 3, n = 0; p >= 0; --p, ++n) {
    const int q = 3 - p;
    turned[n] = 0;
    // x'^p y'^q = Σ_k Σ_l C(p,k) C(q,l) (c x)^k (−s y)^(p−k) (s x)^l (c y)^(q−l)
    for (int k = 0; k <= p; ++k) {
      for (int l = 0; l <= q; ++l) {
        turned[n] += kBinomial[p][k] * kBinomial[q][l] * std::pow(c, k) * std::pow(-s, p - k) * std::pow(s, l) *
                     std::pow(c, q - l) * mu[k + l][3 - k - l];
      }
    }
  }
}

// the features of raw moments m[i][j] (i + j ≤ 3), for any scalar (double, or an
// automatic-differentiation scalar seeded on the ten moments); α in (−π/2, π/2]
template <typename T>
Eigen::Matrix<T, 6, 1> FeaturesOfRaw(const T (&m)[4][4], bool discrete, double Z_star, double a_star) {
  const T xg = m[1][0] / m[0][0], yg = m[0][1] / m[0][0];
  T mu[4][4];
  CentredOfRaw(m, mu);
  const T a = discrete ? T(mu[2][0] + mu[0][2]) : m[0][0];
  const T a_n = Z_star * sqrt(a_star / a);
  const T trace = mu[2][0] + mu[0][2];
  const T c1 = mu[2][0] - mu[0][2], s1 = 2.0 * mu[1][1];
  const T c2 = mu[0][3] - 3.0 * mu[2][1], s2 = mu[3][0] - 3.0 * mu[1][2];
  Eigen::Matrix<T, 6, 1> s;
  s << a_n * xg, a_n * yg, a_n, (c1 * c1 + s1 * s1) / (trace * trace),
      m[0][0] * (c2 * c2 + s2 * s2) / (trace * trace * trace), 0.5 * atan2(s1, c1);
  return s;
}

}  // namespace

ImageMoments DotMoments(const StereoBlobObservation& o, int c, const PinholeIntrinsics& k, bool regions) {
  ImageMoments out;
  for (size_t b = 0; b < o.blobs.size(); ++b) {
    const BlobImageFeature& f = o.blobs[b].image[c];
    const Eigen::Vector2d xy = k.Normalize(Eigen::Vector2d(f.u, f.v));
    // the blob's own central moments in normalised coordinates: a point has none but its
    // unit mass; a region's pixel moments scale by 1/(fu^(p+1) fv^(q+1)) (dx = du/fu)
    double n[5][5] = {};
    if (regions) {
      if (!(f.area_px > 0 && f.moments.mu[2][0] > 0)) {
        throw std::domain_error("moments_ibvs: dot " + std::to_string(b) + " has no measured region");
      }
      for (int p = 0; p <= 4; ++p) {
        for (int q = 0; p + q <= 4; ++q) {
          const double mu = p + q == 0 ? f.area_px : f.moments.mu[p][q];
          n[p][q] = mu / (std::pow(k.fu, p + 1) * std::pow(k.fv, q + 1));
        }
      }
    } else {
      n[0][0] = 1;
    }
    // raw moments about the origin from central ones about the centroid (binomial shift)
    for (int i = 0; i <= 4; ++i) {
      for (int j = 0; i + j <= 4; ++j) {
        for (int p = 0; p <= i; ++p) {
          for (int q = 0; q <= j; ++q) {
            out.m[i][j] += kBinomial[i][p] * kBinomial[j][q] * std::pow(xy.x(), i - p) * std::pow(xy.y(), j - q) * n[p][q];
          }
        }
      }
    }
  }
  return out;
}

Eigen::Matrix<double, 10, 6> RegionMomentInteraction(const ImageMoments& moments, double A, double B, double C) {
  // m(i, j), zero for a negative index (the terms that vanish with i or j)
  auto m = [&](int i, int j) { return i < 0 || j < 0 ? 0.0 : moments.m[i][j]; };
  Eigen::Matrix<double, 10, 6> L;
  for (int r = 0; r < 10; ++r) {
    const int i = kMomentOrder[r][0], j = kMomentOrder[r][1];
    L.row(r) << -i * (A * m(i, j) + B * m(i - 1, j + 1) + C * m(i - 1, j)) - A * m(i, j),
        -j * (A * m(i + 1, j - 1) + B * m(i, j) + C * m(i, j - 1)) - B * m(i, j),
        (i + j + 3) * (A * m(i + 1, j) + B * m(i, j + 1) + C * m(i, j)) - C * m(i, j),
        (i + j + 3) * m(i, j + 1) + j * m(i, j - 1),
        -(i + j + 3) * m(i + 1, j) - i * m(i - 1, j),
        i * m(i - 1, j + 1) - j * m(i + 1, j - 1);
  }
  return L;
}

namespace {
void CentredOf(const ImageMoments& moments, double (&mu)[4][4]) {
  double m[4][4] = {};
  for (const auto& [i, j] : kMomentOrder) m[i][j] = moments.m[i][j];
  CentredOfRaw(m, mu);
}
}  // namespace

MomentsReference ReferenceOf(const ImageMoments& m, bool discrete) {
  double mu[4][4];
  CentredOf(m, mu);
  MomentsReference r;
  r.area = discrete ? mu[2][0] + mu[0][2] : m.m[0][0];
  r.alpha = 0.5 * std::atan2(2 * mu[1][1], mu[2][0] - mu[0][2]);
  for (int p = 3, n = 0; p >= 0; --p, ++n) r.mu3[n] = mu[p][3 - p];
  return r;
}

Eigen::Matrix<double, 6, 1> TahriFeatures(const ImageMoments& moments, bool discrete, double Z_star,
                                          const MomentsReference& reference, bool choose_axis_end,
                                          Eigen::Matrix<double, 6, 10>* d) {
  Eigen::Matrix<double, 6, 1> value;
  if (d == nullptr) {
    double m[4][4] = {};
    for (const auto& [i, j] : kMomentOrder) m[i][j] = moments.m[i][j];
    value = FeaturesOfRaw(m, discrete, Z_star, reference.area);
  } else {
    using Ad = Eigen::AutoDiffScalar<Eigen::Matrix<double, 10, 1>>;
    Ad m[4][4];
    for (int r = 0; r < 10; ++r) {
      const int i = kMomentOrder[r][0], j = kMomentOrder[r][1];
      m[i][j] = Ad(moments.m[i][j], 10, r);
    }
    const Eigen::Matrix<Ad, 6, 1> s = FeaturesOfRaw(m, discrete, Z_star, reference.area);
    for (int f = 0; f < 6; ++f) {
      value[f] = s[f].value();
      d->row(f) = s[f].derivatives().transpose();
    }
  }
  if (choose_axis_end) {
    // this view turned back into the reference's orientation: its third-order moments
    // agree with the reference's when α points along the same end of the axis
    double mu[4][4], turned[4];
    CentredOf(moments, mu);
    TurnedThirdOrder(mu, reference.alpha - value[5], turned);
    double agreement = 0;
    for (int n = 0; n < 4; ++n) agreement += turned[n] * reference.mu3[n];
    if (agreement < 0) value[5] += value[5] > 0 ? -M_PI : M_PI;
  }
  return value;
}

MomentsIbvsController::MomentsIbvsController(const Params& params, double control_period_s)
    : Controller(params, control_period_s), params_(params), cameras_(ParseCameras(params.cameras)) {
  ValidateConfig(params);
}

ObservationNeeds MomentsIbvsController::Needs(const Params& p) {
  ObservationNeeds needs;
  needs.depth = DepthNeed::kScalar;   // Z* of a_n and of the prior's plane
  needs.regions = p.moments == "regions";
  return needs;
}

std::optional<std::string> MomentsIbvsController::Refuses(const Params& p, const Observables& o) {
  if (o.points < 3) return "image moments of fewer than 3 dots leave rotations unobserved; the scenario gives " + std::to_string(o.points);
  if (o.regular_polygon) {
    return "the dots lie on a regular polygon, whose isotropic second moments leave α and P_x undefined at the goal; "
           "use target.layout irregular";
  }
  if (p.cameras == "stereo" && o.cameras < 2) return "cameras=stereo needs two cameras; the scenario has one";
  if (p.depth == "truth" && !o.target_points) return "depth=truth needs the target's true points; the scenario has none";
  return std::nullopt;
}

namespace {

// one camera's view of the dots: its moments, and the depth of L
struct CameraView {
  ImageMoments moments;
  Eigen::Vector3d plane = Eigen::Vector3d::Zero();   // (A, B, C): 1/Z = A x + B y + C
  std::vector<Eigen::Vector2d> xy;                   // each dot's normalised centroid
  std::vector<double> Z;                             // and depth
};

}  // namespace

std::vector<MomentsReference> MomentsIbvsController::References(const StereoBlobObservation& o,
                                                               const StereoCalibration& calibration) const {
  if (cameras_ == 2) RequireStereoObservation(o, "moments_ibvs");
  const bool regions = params_.moments == "regions";
  std::vector<MomentsReference> references;
  for (int c = 0; c < cameras_; ++c) {
    references.push_back(ReferenceOf(DotMoments(o, c, calibration.camera[c].intrinsics, regions), !regions));
  }
  return references;
}

Eigen::VectorXd MomentsIbvsController::FeaturesAt(const StereoBlobObservation& o, const StereoCalibration& calibration,
                                                  const std::vector<MomentsReference>& reference) const {
  if (cameras_ == 2) RequireStereoObservation(o, "moments_ibvs");
  if (!(o.depth_prior_m > 0)) throw std::domain_error("moments_ibvs: no depth prior");
  const bool regions = params_.moments == "regions";
  Eigen::VectorXd s(6 * cameras_);
  for (int c = 0; c < cameras_; ++c) {
    s.segment<6>(6 * c) = TahriFeatures(DotMoments(o, c, calibration.camera[c].intrinsics, regions), !regions,
                                        o.depth_prior_m, reference.at(c));
  }
  return s;
}

Eigen::MatrixXd MomentsIbvsController::InteractionAt(const StereoBlobObservation& o,
                                                     const StereoCalibration& calibration,
                                                     const std::vector<MomentsReference>& reference) const {
  if (cameras_ == 2) RequireStereoObservation(o, "moments_ibvs");
  if (!(o.depth_prior_m > 0)) throw std::domain_error("moments_ibvs: no depth prior");
  const bool regions = params_.moments == "regions", truth = params_.depth == "truth";
  if (truth && o.true_p_E.size() != o.blobs.size()) {
    throw std::domain_error("moments_ibvs: depth truth without the dots' true points");
  }
  Eigen::MatrixXd L(6 * cameras_, 6);
  for (int c = 0; c < cameras_; ++c) {
    const CameraCalibration& camera = calibration.camera[c];
    const PinholeIntrinsics& k = camera.intrinsics;
    const Eigen::Isometry3d X_CE = camera.X_EC.inverse();
    const ImageMoments m = DotMoments(o, c, k, regions);
    // each dot's depth: the prior, or its true point's; and the plane through the true
    // points, 1/Z = A x + B y + C at their normalised projections
    const int n = static_cast<int>(o.blobs.size());
    std::vector<double> Z(n, o.depth_prior_m);
    Eigen::MatrixXd plane_rows(n, 3);
    Eigen::VectorXd inverse_depths(n);
    if (truth) {
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d p_C = X_CE * o.true_p_E[i];
        if (!(p_C.z() > 0)) throw std::domain_error("moments_ibvs: dot " + std::to_string(i) + " has depth <= 0");
        Z[i] = p_C.z();
        plane_rows.row(i) << p_C.x() / p_C.z(), p_C.y() / p_C.z(), 1;
        inverse_depths[i] = 1 / Z[i];
      }
    }
    Eigen::Matrix<double, 10, 6> L_m;
    if (regions) {
      // the target's plane 1/Z = A x + B y + C: through the true points, or at the prior
      const Eigen::Vector3d plane = truth ? Eigen::Vector3d(plane_rows.colPivHouseholderQr().solve(inverse_depths))
                                          : Eigen::Vector3d(0, 0, 1 / o.depth_prior_m);
      L_m = RegionMomentInteraction(m, plane.x(), plane.y(), plane.z());
    } else {
      // d(Σ x^i y^j) = Σ (i x^(i−1) y^j dx + j x^i y^(j−1) dy), each point's (dx, dy) = L_xy T
      L_m.setZero();
      for (int p = 0; p < n; ++p) {
        const Eigen::Vector2d xy = k.Normalize(Eigen::Vector2d(o.blobs[p].image[c].u, o.blobs[p].image[c].v));
        Eigen::Matrix<double, 2, 6> L_xy = PointInteraction(xy, Z[p], PinholeIntrinsics{0, 0, 1, 1, 0, 0});
        for (int r = 0; r < 10; ++r) {
          const int i = kMomentOrder[r][0], j = kMomentOrder[r][1];
          const double dx = i == 0 ? 0 : i * std::pow(xy.x(), i - 1) * std::pow(xy.y(), j);
          const double dy = j == 0 ? 0 : j * std::pow(xy.x(), i) * std::pow(xy.y(), j - 1);
          L_m.row(r) += dx * L_xy.row(0) + dy * L_xy.row(1);
        }
      }
    }
    Eigen::Matrix<double, 6, 10> d_features;
    TahriFeatures(m, !regions, o.depth_prior_m, reference.at(c), false, &d_features);
    L.block<6, 6>(6 * c, 0) = d_features * L_m * TwistTransform(X_CE);
  }
  return L;
}

Eigen::VectorXd MomentsIbvsController::Features(const StereoBlobObservation&) const {
  throw std::logic_error("moments_ibvs: its features are in normalised coordinates and take the calibration (FeaturesAt)");
}

Eigen::MatrixXd MomentsIbvsController::InteractionMatrix(const StereoBlobObservation& o,
                                                         const StereoCalibration& calibration) const {
  return InteractionAt(o, calibration, References(o, calibration));
}

Eigen::VectorXd MomentsIbvsController::Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const {
  RequireSameFeatureCount(s, s_star, "moments_ibvs");
  Eigen::VectorXd e = s - s_star;
  for (Eigen::Index c = 5; c < e.size(); c += 6) e[c] = std::remainder(e[c], 2 * M_PI);
  return e;
}

ControlStep MomentsIbvsController::Compute(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                                           const StereoCalibration& calibration) const {
  const std::vector<MomentsReference> reference = References(desired, calibration);
  ControlStep step;
  step.features = FeaturesAt(current, calibration, reference);
  step.error = Error(step.features, FeaturesAt(desired, calibration, reference));
  step.interaction = ChosenInteraction(
      [&](const StereoBlobObservation& o) { return InteractionAt(o, calibration, reference); }, current, desired);
  SolveTwist(&step);
  return step;
}

namespace {
[[maybe_unused]] const bool kRegistered = Controllers().Register(LawEntryFor<MomentsIbvsController>(
    "moments_ibvs", "Tahri & Chaumette 2005: image moments (x_n, y_n, a_n, P_x, P_y, α) of the dots, points or regions"));
}  // namespace

}  // namespace servobench
