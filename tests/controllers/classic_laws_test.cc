// The classic laws (point_ibvs, pbvs, partitioned) and the adaptive gain against
// independent truth: finite differences of exactly reprojected features for every
// interaction matrix, and closed loops around an ideal kinematic camera (X_WE ←
// X_WE SE3Exp(T Δt) each cycle) for the behaviours the papers predict.

#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "controllers/partitioned.h"
#include "controllers/pbvs.h"
#include "controllers/point_ibvs.h"
#include "controllers/registry.h"
#include "tests/controllers/ideal_points.h"
#include "tests/test_util.h"

namespace servobench {
namespace {

using testing::ObservePoints;
using testing::PointRig;
using testing::SquareTarget_W;

// five points off one plane, with no symmetry (no tie for the farthest pair), around the
// left camera's optical axis 0.5 m ahead
const std::vector<Eigen::Vector3d> kIrregular_W = {{-0.11, -0.04, 0.52},
                                                   {-0.01, -0.06, 0.47},
                                                   {0.02, 0.05, 0.55},
                                                   {-0.08, 0.07, 0.5},
                                                   {-0.06, 0.0, 0.44}};

// a pose of E near the goal, in every direction
Eigen::Isometry3d NearPose() {
  return SE3Exp((Vector6d() << 0.01, -0.02, 0.03, 0.05, -0.04, 0.1).finished());
}

// the columns of ds/dξ for E moved by SE3Exp(ξ), by central differences; difference(a, b)
// is the law's a − b (angles wrapped)
Eigen::MatrixXd NumericInteraction(
    const std::function<Eigen::VectorXd(const Eigen::Isometry3d&)>& features,
    const std::function<Eigen::VectorXd(const Eigen::VectorXd&, const Eigen::VectorXd&)>&
        difference,
    const Eigen::Isometry3d& X_WE, double h) {
  const Eigen::VectorXd s = features(X_WE);
  Eigen::MatrixXd L(s.size(), 6);
  for (int i = 0; i < 6; ++i) {
    const Vector6d xi = Vector6d::Unit(i) * h;
    L.col(i) = difference(features(X_WE * SE3Exp(xi)), features(X_WE * SE3Exp(-xi))) / (2 * h);
  }
  return L;
}

double MaxAbs(const Eigen::MatrixXd& M) { return M.cwiseAbs().maxCoeff(); }

std::string ToString(const Eigen::MatrixXd& M) {
  std::ostringstream out;
  out << M;
  return out.str();
}

TEST(ClassicLawsTest, PointIbvsInteractionMatchesFiniteDifferences) {
  const StereoCalibration cal = PointRig();
  for (const char* cameras : {"mono", "stereo"}) {
    for (const char* depth : {"truth", "stereo"}) {
      if (std::string(cameras) == "mono" && std::string(depth) == "stereo") continue;
      const auto law = MakeController("point_ibvs", {{"cameras", cameras}, {"depth", depth}});
      const int n_cameras = std::string(cameras) == "mono" ? 1 : 2;
      const Eigen::MatrixXd L =
          law->InteractionMatrix(ObservePoints(kIrregular_W, NearPose(), cal, n_cameras), cal);
      const Eigen::MatrixXd numeric = NumericInteraction(
          [&](const Eigen::Isometry3d& X) {
            return law->Features(ObservePoints(kIrregular_W, X, cal, n_cameras));
          },
          [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return law->Error(a, b); },
          NearPose(), 1e-5);
      ASSERT_EQ(L.rows(), 2 * 5 * n_cameras);
      EXPECT_MATRIX_NEAR(L, numeric, 1e-6 * MaxAbs(L));
    }
  }
}

// the features (c*t_c, θu) of the pose law as a function of the current pose, the goal at
// identity; near the goal and 2.5 rad away, where L_θu's [u]× term tells its sign
TEST(ClassicLawsTest, PbvsInteractionMatchesFiniteDifferences) {
  const StereoCalibration cal = PointRig();
  const Eigen::Isometry3d far_pose =
      SE3Exp((Vector6d() << 0.02, 0.01, -0.05, 0.4, -0.3, 2.4).finished());
  struct Case {
    const char* cameras;
    std::vector<Eigen::Vector3d> target;
  };
  for (const Case& c :
       {Case{"mono", SquareTarget_W()}, Case{"mono", kIrregular_W}, Case{"stereo", kIrregular_W}}) {
    const auto law = MakeController("pbvs", {{"cameras", c.cameras}});
    const int n_cameras = std::string(c.cameras) == "mono" ? 1 : 2;
    const StereoBlobObservation desired =
        ObservePoints(c.target, Eigen::Isometry3d::Identity(), cal, n_cameras);
    auto features = [&](const Eigen::Isometry3d& X) {
      return law->Compute(ObservePoints(c.target, X, cal, n_cameras), desired, cal).features;
    };
    for (const Eigen::Isometry3d& X_WE : {NearPose(), far_pose}) {
      const Eigen::MatrixXd L =
          law->Compute(ObservePoints(c.target, X_WE, cal, n_cameras), desired, cal).interaction;
      const Eigen::MatrixXd numeric = NumericInteraction(
          features, [](const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return a - b; }, X_WE,
          1e-5);
      SCOPED_TRACE(std::string(c.cameras) + ", current pose\n" + ToString(X_WE.matrix()));
      EXPECT_MATRIX_NEAR(L, numeric, 1e-6);
    }
  }
}

TEST(ClassicLawsTest, PartitionedInteractionMatchesFiniteDifferences) {
  const StereoCalibration cal = PointRig();
  for (int cameras : {1, 2}) {
    const auto law = MakeController("partitioned", {{"depth", "truth"}});
    const Eigen::MatrixXd L =
        law->InteractionMatrix(ObservePoints(kIrregular_W, NearPose(), cal, cameras), cal);
    const Eigen::MatrixXd numeric = NumericInteraction(
        [&](const Eigen::Isometry3d& X) {
          return law->Features(ObservePoints(kIrregular_W, X, cal, cameras));
        },
        [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return law->Error(a, b); },
        NearPose(), 1e-5);
    ASSERT_EQ(L.rows(), 2 * 5 + 2);
    // the area and angle rows are of order 1, the point rows of order 100 px
    EXPECT_MATRIX_NEAR(L.topRows(10), numeric.topRows(10), 1e-6 * MaxAbs(L.topRows(10)));
    EXPECT_MATRIX_NEAR(L.bottomRows(2), numeric.bottomRows(2), 1e-7);
  }
}

// the ideal loop: exact features, E moved by exactly the commanded twist
struct Loop {
  const Controller& law;
  const std::vector<Eigen::Vector3d>& target_W;
  StereoCalibration cal = PointRig();
  int cameras = 1;
  StereoBlobObservation Observe(const Eigen::Isometry3d& X_WE) const {
    return ObservePoints(target_W, X_WE, cal, cameras);
  }
  ControlStep Step(Eigen::Isometry3d* X_WE, const StereoBlobObservation& desired) const {
    const ControlStep step = law.Compute(Observe(*X_WE), desired, cal);
    *X_WE = *X_WE * SE3Exp(step.twist_E * law.control_period_s());
    return step;
  }
};

Eigen::Isometry3d LeftCameraInWorld(const Eigen::Isometry3d& X_WE) {
  return X_WE * PointRig().camera[kLeft].X_EC;
}

TEST(ClassicLawsTest, IbvsErrorShrinksByTheGainAndConverges) {
  const std::vector<Eigen::Vector3d> target = SquareTarget_W();
  for (const char* cameras : {"mono", "stereo"}) {
    const auto law = MakeController(
        "point_ibvs",
        {{"cameras", cameras}, {"depth", "truth"}, {"gains", std::vector<double>(6, 0.1)}});
    Loop loop{*law, target};
    loop.cameras = std::string(cameras) == "mono" ? 1 : 2;
    const StereoBlobObservation desired = loop.Observe(Eigen::Isometry3d::Identity());
    Eigen::Isometry3d X_WE = SE3Exp((Vector6d() << 0.02, -0.01, -0.05, 0.05, 0.05, 0.3).finished());
    double previous = INFINITY;
    for (int k = 0; k < 300; ++k) {
      const double error = loop.Step(&X_WE, desired).error.norm();
      // with L at the current features and true depths ė = −λ e: e_{k+1} ≈ (1 − λ) e_k
      if (k > 0 && k < 5) {
        EXPECT_NEAR(error / previous, 0.9, 0.02) << cameras << " cycle " << k;
      }
      previous = error;
    }
    EXPECT_LT(previous, 1e-6) << cameras;
    EXPECT_LT(SE3Log(X_WE).norm(), 1e-6) << cameras;
  }
}

// the distance of p from the line through a and b
double DistanceFromLine(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                        const Eigen::Vector3d& b) {
  return (p - a).cross((b - a).normalized()).norm();
}

// Continuous PBVS moves the controlled frame's origin straight to the goal. Each cycle of
// the ideal loop is a screw motion at constant body twist: its translation is the
// commanded one turned by the left Jacobian of the cycle's rotation, off the line by at
// most λ²θ_k|t_k|/2 with θ_k, |t_k| shrinking by (1 − λ) a cycle, a sum of at most
// λθ₀|t₀| / (2(2 − λ)): with λ = 0.1 and θ₀ = 0.8 rad about 2% of the chord. Point IBVS
// from the same start strays far more (the bound tells the two apart).
TEST(ClassicLawsTest, PbvsMovesTheCameraCentreOnAStraightLineAndConverges) {
  const std::vector<Eigen::Vector3d> target = SquareTarget_W();
  const double lambda = 0.1, theta0 = 0.8;
  for (const char* cameras : {"mono", "stereo"}) {
    const auto law =
        MakeController("pbvs", {{"cameras", cameras}, {"gains", std::vector<double>(6, lambda)}});
    Loop loop{*law, target};
    loop.cameras = std::string(cameras) == "mono" ? 1 : 2;
    const bool mono = loop.cameras == 1;
    // the frame whose origin goes straight: the left camera (mono), E (stereo)
    auto origin = [&](const Eigen::Isometry3d& X_WE) {
      return Eigen::Vector3d((mono ? LeftCameraInWorld(X_WE) : X_WE).translation());
    };
    const StereoBlobObservation desired = loop.Observe(Eigen::Isometry3d::Identity());
    Eigen::Isometry3d X_WC = LeftCameraInWorld(Eigen::Isometry3d::Identity());
    X_WC.translate(Eigen::Vector3d(0.06, -0.04, -0.12));
    X_WC.rotate(Eigen::AngleAxisd(theta0, Eigen::Vector3d(0.3, -0.5, 1).normalized()));
    Eigen::Isometry3d X_WE = X_WC * PointRig().camera[kLeft].X_EC.inverse();
    const Eigen::Vector3d start = origin(X_WE), goal = origin(Eigen::Isometry3d::Identity());
    double farthest = 0;
    for (int k = 0; k < 400; ++k) {
      loop.Step(&X_WE, desired);
      farthest = std::max(farthest, DistanceFromLine(origin(X_WE), start, goal));
    }
    const double chord = (goal - start).norm();
    const double theta_start = mono ? theta0 : RotationLog(X_WC.linear()).norm();
    const double bound = 1.05 * lambda * theta_start / (2 * (2 - lambda));
    EXPECT_LT(farthest / chord, bound) << cameras;
    EXPECT_LT(SE3Log(X_WE).norm(), 1e-9) << cameras;
    if (!mono) continue;
    const auto ibvs = MakeController(
        "point_ibvs", {{"depth", "truth"}, {"gains", std::vector<double>(6, lambda)}});
    Loop ibvs_loop{*ibvs, target};
    X_WE = X_WC * PointRig().camera[kLeft].X_EC.inverse();
    double ibvs_farthest = 0;
    for (int k = 0; k < 400; ++k) {
      ibvs_loop.Step(&X_WE, desired);
      ibvs_farthest = std::max(ibvs_farthest, DistanceFromLine(origin(X_WE), start, goal));
    }
    EXPECT_GT(ibvs_farthest / chord, 5 * bound);
  }
}

TEST(ClassicLawsTest, PartitionedConverges) {
  const std::vector<Eigen::Vector3d> target = SquareTarget_W();
  for (const char* depth : {"truth", "goal"}) {
    const auto law =
        MakeController("partitioned", {{"depth", depth}, {"gains", std::vector<double>(6, 0.1)}});
    Loop loop{*law, target};
    const StereoBlobObservation desired = loop.Observe(Eigen::Isometry3d::Identity());
    Eigen::Isometry3d X_WE = SE3Exp((Vector6d() << 0.03, -0.02, -0.1, 0.1, -0.08, 1.5).finished());
    for (int k = 0; k < 600; ++k) loop.Step(&X_WE, desired);
    EXPECT_LT(SE3Log(X_WE).norm(), 1e-6) << depth;
  }
}

// Chaumette's classic failure (C&H 2006, § "Stability analysis"): for a rotation of π
// about the optical axis, point IBVS with L at the current features commands a pure
// retreat; near π it retreats far before it turns. The pose law turns on the spot.
TEST(ClassicLawsTest, RotationAboutTheOpticalAxisMakesIbvsRetreatAndNotPbvs) {
  const std::vector<Eigen::Vector3d> target = SquareTarget_W();
  const Eigen::Vector3d centre_W = Eigen::Vector3d(-0.05, 0, 0.5);
  const double depth_start = 0.5;
  for (double angle_deg : {150.0, 170.0, 180.0}) {
    Eigen::Isometry3d X_WC = LeftCameraInWorld(Eigen::Isometry3d::Identity());
    X_WC.rotate(Eigen::AngleAxisd(angle_deg * M_PI / 180, Eigen::Vector3d::UnitZ()));
    const Eigen::Isometry3d X_WE_start = X_WC * PointRig().camera[kLeft].X_EC.inverse();
    std::map<std::string, double> retreat_m;
    for (const char* name : {"point_ibvs", "pbvs", "partitioned"}) {
      Json params = {{"gains", std::vector<double>(6, 0.1)}};
      if (std::string(name) != "pbvs") params["depth"] = "truth";
      const auto law = MakeController(name, params);
      Loop loop{*law, target};
      const StereoBlobObservation desired = loop.Observe(Eigen::Isometry3d::Identity());
      Eigen::Isometry3d X_WE = X_WE_start;
      double deepest = depth_start;
      for (int k = 0; k < 400 && deepest < 10 * depth_start; ++k) {
        loop.Step(&X_WE, desired);
        deepest = std::max(deepest, (LeftCameraInWorld(X_WE).inverse() * centre_W).z());
      }
      retreat_m[name] = deepest - depth_start;
    }
    EXPECT_GT(retreat_m["point_ibvs"], 0.3 * depth_start) << angle_deg << "°";
    EXPECT_LT(retreat_m["pbvs"], 1e-3) << angle_deg << "°";
    EXPECT_LT(retreat_m["partitioned"], 1e-3) << angle_deg << "°";
  }
}

TEST(ClassicLawsTest, AdaptiveGainHasItsDefiningProperties) {
  AdaptiveGain g;
  g.zero = 0.4, g.infinity = 0.1, g.slope = 3;
  ASSERT_NO_THROW(g.Validate());
  EXPECT_NEAR(g.At(0), 0.4, 1e-15);     // λ(0) = λ0
  EXPECT_NEAR(g.At(1e6), 0.1, 1e-15);   // λ(∞) = λ∞
  const double h = 1e-6;
  EXPECT_NEAR((g.At(h) - g.At(-h)) / (2 * h), -3,
              1e-6);   // λ'(0) = −λ'0: ViSP's slope is a magnitude
  for (double x = 0; x < 2; x += 0.1) EXPECT_LT(g.At(x + 0.1), g.At(x));
  AdaptiveGain constant = g;
  constant.infinity = constant.zero;
  EXPECT_EQ(constant.At(0), constant.At(100));
}

// on, the adaptive gain scales every law's twist by λ(‖e‖∞)/λ0: Λ_eff = Λ λ(‖e‖∞)/λ0
TEST(ClassicLawsTest, AdaptiveGainScalesTheTwistOfEveryLaw) {
  const std::vector<Eigen::Vector3d> target = SquareTarget_W();
  const Json adaptive = {{"zero", 0.4}, {"infinity", 0.1}, {"slope", 0.05}};
  for (const char* name : {"point_ibvs", "pbvs", "partitioned"}) {
    const auto constant = MakeController(name, {{"gains", std::vector<double>(6, 0.4)}});
    const auto adapted =
        MakeController(name, {{"gains", std::vector<double>(6, 0.4)}, {"adaptive_gain", adaptive}});
    Loop loop{*constant, target};
    const StereoBlobObservation desired = loop.Observe(Eigen::Isometry3d::Identity());
    const StereoBlobObservation current = loop.Observe(NearPose());
    const ControlStep a = constant->Compute(current, desired, loop.cal);
    const ControlStep b = adapted->Compute(current, desired, loop.cal);
    const double lambda = 0.3 * std::exp(-0.05 * a.error.cwiseAbs().maxCoeff() / 0.3) + 0.1;
    SCOPED_TRACE(name);
    EXPECT_MATRIX_NEAR(b.twist_E, a.twist_E * lambda / 0.4, 1e-12 * a.twist_E.norm());
    EXPECT_MATRIX_NEAR(adapted->Gains(a.error), Vector6d::Constant(lambda), 1e-15);
  }
}

TEST(ClassicLawsTest, BadObservationsGiveAClearException) {
  const StereoCalibration cal = PointRig();
  const std::vector<Eigen::Vector3d> target = SquareTarget_W();
  const StereoBlobObservation mono = ObservePoints(target, NearPose(), cal, 1);
  const StereoBlobObservation mono_goal =
      ObservePoints(target, Eigen::Isometry3d::Identity(), cal, 1);
  StereoBlobObservation no_truth = mono, no_truth_goal = mono_goal, no_model = mono,
                        no_model_goal = mono_goal;
  no_truth.true_p_E.clear();
  no_truth_goal.true_p_E.clear();
  no_model.model_T.clear();
  no_model_goal.model_T.clear();
  StereoBlobObservation three = mono, three_goal = mono_goal;
  for (StereoBlobObservation* o : {&three, &three_goal}) {
    o->blobs.pop_back();
    o->true_p_E.pop_back();
    o->model_T.pop_back();
  }
  auto refuses = [&](const char* name, const Json& params, const StereoBlobObservation& current,
                     const StereoBlobObservation& desired, const std::string& says) {
    try {
      MakeController(name, params)->Compute(current, desired, cal);
      ADD_FAILURE() << name << " " << params.dump() << " took it";
    } catch (const std::domain_error& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  refuses("point_ibvs", {{"cameras", "stereo"}}, mono, mono_goal, "mono observation");
  refuses("point_ibvs", {{"depth", "stereo"}}, mono, mono_goal, "no stereo points");
  refuses("point_ibvs", {{"depth", "truth"}}, no_truth, mono_goal, "true points");
  refuses("point_ibvs", {{"depth", "goal"}}, mono, no_truth_goal, "no true points");
  refuses("pbvs", {{"cameras", "stereo"}}, mono, mono_goal, "mono observation");
  refuses("pbvs", Json::object(), no_model, no_model_goal, "no target model");
  refuses("pbvs", Json::object(), three, three_goal, "at least 4 dots");
  refuses("pbvs", Json::object(), three, mono_goal, "points against");
  refuses("partitioned", {{"depth", "truth"}}, no_truth, mono_goal, "true points");
  StereoBlobObservation two = three, two_goal = three_goal;
  two.blobs.pop_back();
  two_goal.blobs.pop_back();
  refuses("partitioned", Json::object(), two, two_goal, "at least 3");
}

TEST(ClassicLawsTest, BadParametersAreConfigErrors) {
  auto refused = [](const char* name, const Json& params, const std::string& says) {
    try {
      MakeController(name, params);
      ADD_FAILURE() << name << " took " << params.dump();
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  refused("point_ibvs", {{"cameras", "trinocular"}}, "$.cameras: unknown value 'trinocular' (known: mono, stereo)");
  refused("pbvs", {{"cameras", "both"}}, "$.cameras: unknown value 'both'");
  refused("point_ibvs", {{"depth", "laser"}}, "$.depth: unknown value 'laser'");
  refused("partitioned", {{"depth", "stereo_true"}}, "$.depth: unknown value 'stereo_true'");
  refused("partitioned", {{"cameras", "mono"}}, "$.cameras: unknown key");   // mono only: no choice
  refused("point_ibvs", {{"adaptive_gain", {{"zero", 0.2}, {"infinity", 0.3}, {"slope", 1}}}},
          "$.adaptive_gain: infinity = 0.3");
  refused("pbvs", {{"adaptive_gain", {{"zero", 2}, {"infinity", 0.3}, {"slope", 1}}}},
          "$.adaptive_gain.zero: 2 is out of range 0 or (0, 2)");
  refused("partitioned", {{"adaptive_gain", {{"zero", 0.5}, {"infinity", 0.3}, {"slope", 0}}}},
          "$.adaptive_gain: slope = 0");
  refused("blob2d", {{"adaptive_gain", {{"zero", 0.5}}}}, "$.adaptive_gain: infinity = 0");
  refused("blob3d",
          {{"adaptive_gain", {{"zero", 0.5}, {"infinity", 0.1}, {"slope", 1}, {"rate", 1}}}},
          "$.adaptive_gain.rate: unknown key");
  // the defaults: the adaptive gain off, one camera, the goal's depths
  EXPECT_EQ(Controllers().Find("point_ibvs").defaults,
            Json::parse(R"({"gains": [0.1, 0.1, 0.1, 0.1, 0.1, 0.1], "interaction": "current",
                "adaptive_gain": {"zero": 0, "infinity": 0, "slope": 0}, "cameras": "mono", "depth": "goal"})"));
}

}  // namespace
}  // namespace servobench
