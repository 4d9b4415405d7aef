// The one place where controllers are registered.

#include "controllers/blob2d.h"
#include "controllers/blob3d.h"
#include "controllers/registry.h"

namespace servobench {
namespace {

template <typename T>
ControllerFactory Make() {
  return [](const ControllerConfig& config) { return std::make_unique<T>(config); };
}

ControllerRegistry Build() {
  ControllerRegistry r("controller");
  r.Register({"blob2d", "Cervera et al. 2D: (u, v, θ) per blob and camera, eq. 11–13",
              Make<Blob2dController>()});
  r.Register({"blob3d", "Cervera et al. 3D: stereo point and axis direction per blob, eq. 18",
              Make<Blob3dController>()});
  return r;
}

template <typename T>
TcpServoFactory MakeTcp() {
  return [](const TcpServoConfig& config) { return std::make_unique<T>(config); };
}

TcpServoRegistry BuildTcp() {
  TcpServoRegistry r("TCP servo law");
  r.Register({"projection_jacobian",
              "Pauli et al.: J from the projection matrices at the current TCP, eqs. 6–9",
              MakeTcp<ProjectionJacobianLaw>()});
  r.Register({"initial_jacobian", "baseline: the first cycle's J, kept constant",
              MakeTcp<InitialJacobianLaw>()});
  r.Register({"broyden", "baseline: uncalibrated, Broyden rank-one updates of the first J",
              MakeTcp<BroydenLaw>()});
  return r;
}

}  // namespace

const ControllerRegistry& Controllers() {
  static const ControllerRegistry registry = Build();
  return registry;
}

const TcpServoRegistry& TcpServoLaws() {
  static const TcpServoRegistry registry = BuildTcp();
  return registry;
}

}  // namespace servobench
