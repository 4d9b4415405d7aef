#pragma once
// Headless rendering of MuJoCo cameras through EGL: the EGL device platform first (a GPU
// where there is one, Mesa's software device otherwise), then Mesa's surfaceless
// platform. Never falls back silently: the chosen platform and the GL vendor/renderer
// are kept for run metadata, and every failure names its step and the EGL error code.
// One Renderer per process (one GL context, current on the constructing thread).

#include <memory>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/core/types.hpp>

namespace servobench {

class World;

struct RenderOptions {
  int width = 320;         // image size in pixels
  int height = 240;
  bool shadows = false;    // the 4096² shadow map dominates llvmpipe's cost
  int multisamples = 0;    // MuJoCo's default is 4; 0 keeps edges crisp and cheap

  template <typename V>
  void Describe(V& v) {
    v("width", width, "image width, px; [1, 8192]");
    v("height", height, "image height, px; [1, 8192]");
    v("shadows", shadows, "render shadows (the 4096² shadow map dominates llvmpipe's cost)");
    v("multisamples", multisamples, "MSAA samples (0: crisp, cheap edges; MuJoCo's default is 4); [0, 16]");
  }
  /// Throws ConfigError naming the offending value.
};

struct RenderedView {
  cv::Mat bgr;      // CV_8UC3, top row first, OpenCV's BGR channel order
  cv::Mat depth_m;  // CV_32F metric depth along the optical axis (empty unless asked)
};

class Renderer {
 public:
  /// Creates the EGL display and GL context. Throws EnvironmentError when EGL is
  /// unavailable, std::logic_error when another Renderer is alive in this process.
  explicit Renderer(const RenderOptions& options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Renders camera camera_id of the world in its current state (kinematics must be up
  /// to date: World::Step and World::Forward leave them so).
  RenderedView Render(World& world, int camera_id, bool with_depth = false);

  /// Renders only `window` (pixels of the options' full image, top-left origin) of camera
  /// camera_id's image, at full resolution: the crop of Render's image but for a few
  /// antialiased edge pixels (an off-axis frustum in single precision: docs/performance.md, Rendering
  /// notes), at the cost of the window's fill. Throws
  /// std::out_of_range when the window is empty or leaves the image.
  RenderedView RenderWindow(World& world, int camera_id, const cv::Rect& window);

  /// Milliseconds spent so far in MuJoCo's own part of the renders (scene update, draw,
  /// readback), without the conversion to an OpenCV image: what a raw render costs.
  double raw_render_ms() const { return raw_render_ms_; }

  const RenderOptions& options() const { return options_; }
  const std::string& egl_platform() const { return egl_platform_; }  // "device" / "surfaceless"
  const std::string& gl_vendor() const { return gl_vendor_; }
  const std::string& gl_renderer() const { return gl_renderer_; }
  const std::string& gl_version() const { return gl_version_; }

 private:
  struct Impl;
  void PrepareFor(World& world);
  RenderedView Draw(World& world, int camera_id, const cv::Rect& window, bool with_depth);

  RenderOptions options_;
  std::unique_ptr<Impl> impl_;
  std::string egl_platform_, gl_vendor_, gl_renderer_, gl_version_;
  double raw_render_ms_ = 0;
};

}  // namespace servobench
