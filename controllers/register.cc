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
  ControllerRegistry r;
  r.Register({"blob2d", "Cervera et al. 2D: (u, v, θ) per blob and camera, eq. 11–13",
              Make<Blob2dController>()});
  r.Register({"blob3d", "Cervera et al. 3D: stereo point and axis direction per blob, eq. 18",
              Make<Blob3dController>()});
  return r;
}

}  // namespace

const ControllerRegistry& Controllers() {
  static const ControllerRegistry registry = Build();
  return registry;
}

}  // namespace servobench
