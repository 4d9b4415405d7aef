// A test-only scenario, from this one file and nothing else: the free camera with its goal
// tilted by `tilt_deg` about the target's x axis, and a metric of its own, the final view
// angle (between the camera's optical axis and the target's normal). It derives from the
// free camera, adds one parameter and to its judge, and registers itself; the extension test
// (extension_test.cc) checks that both reach describe, sweeps, summaries and compare.

#include <cmath>

#include "harness/scenarios/free_camera.h"

namespace servobench {
namespace {

class TiltedCameraScenario : public FreeCameraScenario {
 public:
  struct Params : FreeCameraScenario::Params {
    double tilt_deg = 10;

    template <typename V>
    void Describe(V& v) {
      FreeCameraScenario::Params::Describe(v);
      v("tilt_deg", tilt_deg, "the goal turned about the target's x axis by this, deg; [0, 30]");
    }
  };

  TiltedCameraScenario(const EpisodeConfig& config, const Params& params)
      : FreeCameraScenario(config, Tilted(params)) {}

  void Judge(ServoLoop& loop) override {
    FreeCameraScenario::Judge(loop);
    if (loop.record().trace.empty()) return;   // it never reached its servo
    const Eigen::Vector3d z_E = loop.last_observed_X_WE().linear().col(2), z_T = episode_.X_WT.linear().col(2);
    loop.TaskMetric("final_view_angle_deg", std::acos(std::min(1.0, std::abs(z_E.dot(z_T)))) * 180 / M_PI);
  }

 private:
  // the goal turned about the target's x axis: θu composed on the goal's R_ET
  static Params Tilted(Params p) {
    const Eigen::Matrix3d R_ET = p.goal.X_ET().linear() *
                                 Eigen::AngleAxisd(p.tilt_deg * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
    const Eigen::AngleAxisd thetau(R_ET);
    p.goal.thetau_deg = thetau.axis() * thetau.angle() * 180 / M_PI;
    return p;
  }
};

[[maybe_unused]] const bool kRegistered = Scenarios().Register(ScenarioEntryFor<TiltedCameraScenario>(
    "test_tilted_camera", "test only: the free camera with a tilted goal",
    {HigherIsBetter("final_view_angle_deg", "deg", "angle between the optical axis and the target's normal at the end")
         .Gate(1, 0)}));

}  // namespace
}  // namespace servobench
