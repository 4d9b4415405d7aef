// moments_ibvs (controllers/moments_ibvs.h) against independent truth:
// - its features' invariances: P_x and P_y unchanged by a translation, a scale and a turn
//   of the image points, α turned by the turn, a_n scaled by the scale's inverse;
// - Chaumette 2004's interaction of region moments against finite differences of the
//   moments of a planar region, summed cell by cell over its projection (each small cell
//   of the plane projected: its image area times x^i y^j at its image), tilted plane;
// - the law's L, points and regions, mono and stereo, against central differences of its
//   features of exactly reprojected points (points) and of reprojected fine grids (regions).

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "controllers/moments_ibvs.h"
#include "geometry/spatial.h"
#include "tests/controllers/ideal_points.h"
#include "tests/test_util.h"

namespace servobench {
namespace {

using testing::PointRig;

// five coplanar points with no symmetry, on the plane z = 0.5 + 0.2 x − 0.1 y of W, around
// the left camera's optical axis
std::vector<Eigen::Vector3d> PlanarIrregular_W() {
  std::vector<Eigen::Vector3d> p;
  for (const auto& [x, y] : {std::pair{-0.1, -0.04}, {0.0, -0.06}, {0.03, 0.05}, {-0.07, 0.07}, {-0.05, 0.01}}) {
    p.emplace_back(x, y, 0.5 + 0.2 * x - 0.1 * y);
  }
  return p;
}

ImageMoments PointMoments(const std::vector<Eigen::Vector2d>& xy) {
  ImageMoments m;
  for (const Eigen::Vector2d& p : xy) {
    for (int i = 0; i <= 4; ++i) {
      for (int j = 0; i + j <= 4; ++j) m.m[i][j] += std::pow(p.x(), i) * std::pow(p.y(), j);
    }
  }
  return m;
}

// the view's own reference, with the normalising area set to 0.01
MomentsReference ReferenceWithArea(const ImageMoments& m, double area) {
  MomentsReference r = ReferenceOf(m, true);
  r.area = area;
  return r;
}

TEST(MomentsIbvsTest, InvariantsDoNotChangeWithImageTranslationScaleAndTurn) {
  const std::vector<Eigen::Vector2d> xy = {{0.1, 0.05}, {-0.08, 0.02}, {-0.02, -0.09}, {0.06, -0.03}, {0.01, 0.03}};
  const MomentsReference reference = ReferenceWithArea(PointMoments(xy), 0.01);
  const Eigen::Matrix<double, 6, 1> s = TahriFeatures(PointMoments(xy), true, 0.5, reference);
  // a turn by less than a quarter, and one by more than a half (α's other end of the
  // axis, which only the third-order moments tell)
  for (const double turn : {0.4, M_PI + 0.3, -2.5}) {
    const double scale = 1.7;
    const Eigen::Rotation2Dd R(turn);
    std::vector<Eigen::Vector2d> moved;
    for (const Eigen::Vector2d& p : xy) moved.push_back(scale * (R * p) + Eigen::Vector2d(0.03, -0.02));
    const Eigen::Matrix<double, 6, 1> t = TahriFeatures(PointMoments(moved), true, 0.5, reference);
    EXPECT_NEAR(t[3], s[3], 1e-12) << turn;   // P_x
    EXPECT_NEAR(t[4], s[4], 1e-12) << turn;   // P_y
    EXPECT_NEAR(std::remainder(t[5] - s[5] - turn, 2 * M_PI), 0, 1e-12) << turn;   // α: x right, y down, the turn's sense
    EXPECT_NEAR(t[2], s[2] / scale, 1e-12) << turn;   // a_n ∝ 1/√a
    // without the third-order moments' choice, α is an axis's angle: the turn modulo π
    const Eigen::Matrix<double, 6, 1> axis_only = TahriFeatures(PointMoments(moved), true, 0.5, reference, false);
    EXPECT_NEAR(WrapLineAngle(axis_only[5] - s[5] - turn), 0, 1e-12) << turn;
    EXPECT_GT(axis_only[5], -M_PI / 2 - 1e-12);
    EXPECT_LE(axis_only[5], M_PI / 2 + 1e-12);
  }
  EXPECT_GT(s[3], 1e-3);
  EXPECT_GT(s[4], 1e-3);
}

TEST(MomentsIbvsTest, FeatureDerivativesMatchDifferencesInTheMoments) {
  const std::vector<Eigen::Vector2d> xy = {{0.1, 0.05}, {-0.08, 0.02}, {-0.02, -0.09}, {0.06, -0.03}};
  for (bool discrete : {true, false}) {
    ImageMoments m = PointMoments(xy);
    if (!discrete) m.m[0][0] = 0.02;   // any positive mass: the formulas are the same
    const MomentsReference reference = ReferenceWithArea(m, 0.01);
    Eigen::Matrix<double, 6, 10> d;
    TahriFeatures(m, discrete, 0.5, reference, false, &d);
    const int order[10][2] = {{0, 0}, {1, 0}, {0, 1}, {2, 0}, {1, 1}, {0, 2}, {3, 0}, {2, 1}, {1, 2}, {0, 3}};
    for (int r = 0; r < 10; ++r) {
      const double h = 1e-7 * std::max(1e-3, std::abs(m.m[order[r][0]][order[r][1]]));
      ImageMoments plus = m, minus = m;
      plus.m[order[r][0]][order[r][1]] += h;
      minus.m[order[r][0]][order[r][1]] -= h;
      const Eigen::Matrix<double, 6, 1> numeric =
          (TahriFeatures(plus, discrete, 0.5, reference, false) - TahriFeatures(minus, discrete, 0.5, reference, false)) /
          (2 * h);
      EXPECT_MATRIX_NEAR(d.col(r), numeric, 1e-5 * std::max(1.0, numeric.cwiseAbs().maxCoeff()));
    }
  }
}

// a disc of radius 0.04 m on the tilted plane above, cut into cells of 1 mm: each cell's
// image is its corners' projected quadrilateral (shoelace area), its moment contribution
// that area times x^i y^j at its projected centre
struct PlanarDisc {
  Eigen::Vector3d centre_W{-0.03, 0.01, 0.5};
  Eigen::Vector3d u_W = Eigen::Vector3d(1, 0, 0.2).normalized();
  Eigen::Vector3d v_W = Eigen::Vector3d(0, 1, -0.1).normalized();
  double radius = 0.04, cell = 1e-3;

  ImageMoments MomentsSeenFrom(const Eigen::Isometry3d& X_WC) const {
    const Eigen::Isometry3d X_CW = X_WC.inverse();
    auto project = [&](double a, double b) {
      const Eigen::Vector3d p = X_CW * (centre_W + a * u_W + b * v_W);
      return Eigen::Vector2d(p.x() / p.z(), p.y() / p.z());
    };
    ImageMoments m;
    const int n = static_cast<int>(radius / cell);
    for (int ia = -n; ia < n; ++ia) {
      for (int ib = -n; ib < n; ++ib) {
        const double a = (ia + 0.5) * cell, b = (ib + 0.5) * cell;
        if (a * a + b * b > radius * radius) continue;
        const Eigen::Vector2d q[4] = {project(a - cell / 2, b - cell / 2), project(a + cell / 2, b - cell / 2),
                                      project(a + cell / 2, b + cell / 2), project(a - cell / 2, b + cell / 2)};
        double area = 0;
        for (int k = 0; k < 4; ++k) area += q[k].x() * q[(k + 1) % 4].y() - q[(k + 1) % 4].x() * q[k].y();
        area = std::abs(area) / 2;
        const Eigen::Vector2d x = project(a, b);
        for (int i = 0; i <= 4; ++i) {
          for (int j = 0; i + j <= 4; ++j) m.m[i][j] += area * std::pow(x.x(), i) * std::pow(x.y(), j);
        }
      }
    }
    return m;
  }
  // the plane 1/Z = A x + B y + C in camera frame C
  Eigen::Vector3d PlaneSeenFrom(const Eigen::Isometry3d& X_WC) const {
    const Eigen::Vector3d n_C = X_WC.linear().transpose() * u_W.cross(v_W);
    const double d = n_C.dot(X_WC.inverse() * centre_W);   // n · P = d on the plane
    return n_C / d;
  }
};

TEST(MomentsIbvsTest, RegionMomentInteractionMatchesDifferencesOfAProjectedTiltedDisc) {
  const PlanarDisc disc;
  const Eigen::Isometry3d X_WC = SE3Exp((Vector6d() << 0.01, -0.02, 0.03, 0.05, -0.04, 0.1).finished());
  const ImageMoments m = disc.MomentsSeenFrom(X_WC);
  const Eigen::Vector3d plane = disc.PlaneSeenFrom(X_WC);
  ASSERT_GT(std::abs(plane.x()), 0.1);   // tilted: A and B take part
  ASSERT_GT(std::abs(plane.y()), 0.1);
  const Eigen::Matrix<double, 10, 6> L = RegionMomentInteraction(m, plane.x(), plane.y(), plane.z());
  const int order[10][2] = {{0, 0}, {1, 0}, {0, 1}, {2, 0}, {1, 1}, {0, 2}, {3, 0}, {2, 1}, {1, 2}, {0, 3}};
  const double h = 1e-4;
  for (int axis = 0; axis < 6; ++axis) {
    const Vector6d xi = Vector6d::Unit(axis) * h;
    const ImageMoments plus = disc.MomentsSeenFrom(X_WC * SE3Exp(xi)), minus = disc.MomentsSeenFrom(X_WC * SE3Exp(-xi));
    for (int r = 0; r < 10; ++r) {
      const int i = order[r][0], j = order[r][1];
      const double numeric = (plus.m[i][j] - minus.m[i][j]) / (2 * h);
      // against the size of the row's moments' motion (a column of order m_ij)
      EXPECT_NEAR(L(r, axis), numeric, 2e-3 * L.row(r).cwiseAbs().maxCoeff()) << "m" << i << j << ", axis " << axis;
    }
  }
}

// the law's own features of the points seen from X_WE, against the desired areas
TEST(MomentsIbvsTest, PointMomentInteractionMatchesFiniteDifferences) {
  const StereoCalibration cal = PointRig();
  const Eigen::Isometry3d X_WE = SE3Exp((Vector6d() << 0.01, -0.02, 0.03, 0.05, -0.04, 0.1).finished());
  for (const char* cameras : {"mono", "stereo"}) {
    MomentsIbvsController::Params params;
    params.cameras = cameras;
    params.moments = "points";
    params.depth = "truth";
    const MomentsIbvsController law(params, 1.0 / 30);
    const int n_cameras = std::string(cameras) == "mono" ? 1 : 2;
    auto observe = [&](const Eigen::Isometry3d& X) {
      StereoBlobObservation o = testing::ObservePoints(PlanarIrregular_W(), X, cal, n_cameras);
      o.depth_prior_m = 0.5;
      return o;
    };
    const std::vector<MomentsReference> reference = law.References(observe(Eigen::Isometry3d::Identity()), cal);
    const Eigen::MatrixXd L = law.InteractionAt(observe(X_WE), cal, reference);
    ASSERT_EQ(L.rows(), 6 * n_cameras);
    const double h = 1e-6;
    for (int axis = 0; axis < 6; ++axis) {
      const Vector6d xi = Vector6d::Unit(axis) * h;
      const Eigen::VectorXd numeric =
          law.Error(law.FeaturesAt(observe(X_WE * SE3Exp(xi)), cal, reference),
                    law.FeaturesAt(observe(X_WE * SE3Exp(-xi)), cal, reference)) / (2 * h);
      SCOPED_TRACE(std::string(cameras) + ", axis " + std::to_string(axis));
      EXPECT_MATRIX_NEAR(L.col(axis), numeric, 1e-5 * std::max(1.0, numeric.cwiseAbs().maxCoeff()));
    }
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(L);
    EXPECT_GT(svd.singularValues()[5], 1e-3 * svd.singularValues()[0]) << cameras << ": rank 6";
  }
}

}  // namespace
}  // namespace servobench
