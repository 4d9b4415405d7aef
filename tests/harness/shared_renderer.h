#pragma once
// The one renderer a test process may have, shared by the harness tests.

#include <memory>

#include "harness/renderer.h"

namespace servobench::testing {

/// Made on first use; the options of the first call win.
inline Renderer& SharedRenderer(const RenderOptions& options = {}) {
  static std::unique_ptr<Renderer> renderer;
  if (!renderer) renderer = std::make_unique<Renderer>(options);
  return *renderer;
}

}  // namespace servobench::testing
