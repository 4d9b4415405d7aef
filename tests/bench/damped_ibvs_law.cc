// A test-only twist law, from this one file and nothing else: point IBVS whose inverse is
// damped least squares (Wampler 1986; Nakamura & Hanafusa 1986), L⁺ = (LᵀL + μ²I)⁻¹Lᵀ,
// with μ = `damping`. It overrides only Controller::Inverse, and registers itself; the
// extension test (extension_test.cc) checks that it reaches describe, sweeps and summaries.

#include <Eigen/Dense>

#include "controllers/point_ibvs.h"
#include "controllers/registry.h"

namespace servobench {
namespace {

class DampedIbvsController : public PointIbvsController {
 public:
  struct Params : PointIbvsController::Params {
    double damping = 0.01;   // μ, in the units of L's singular values

    template <typename V>
    void Describe(V& v) {
      PointIbvsController::Params::Describe(v);
      v("damping", damping, "μ of the damped least-squares inverse, in the units of L's singular values; [0, 1000]");
    }
  };
  DampedIbvsController(const Params& params, double control_period_s)
      : PointIbvsController(params, control_period_s), damping_(params.damping) {}

  Eigen::MatrixXd Inverse(const Eigen::MatrixXd& L) const override {
    return (L.transpose() * L + damping_ * damping_ * Eigen::MatrixXd::Identity(L.cols(), L.cols()))
               .inverse() * L.transpose();
  }

 private:
  double damping_;
};

[[maybe_unused]] const bool kRegistered = Controllers().Register(LawEntryFor<DampedIbvsController>(
    "test_damped_ibvs", "test only: point IBVS with a damped least-squares inverse"));

}  // namespace
}  // namespace servobench
