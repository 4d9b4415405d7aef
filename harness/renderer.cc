#include "harness/renderer.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>
#include <mujoco/mujoco.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "config/json_archive.h"
#include "harness/errors.h"
#include "harness/world.h"

namespace servobench {
namespace {

std::atomic<bool> renderer_alive{false};

std::string Hex(EGLint code) {
  char buf[16];
  std::snprintf(buf, sizeof(buf), "0x%04X", static_cast<unsigned>(code));
  return buf;
}

bool HasExtension(const char* list, const char* name) {
  if (!list) return false;
  const size_t n = std::strlen(name);
  for (const char* p = std::strstr(list, name); p; p = std::strstr(p + 1, name)) {
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  }
  return false;
}

constexpr EGLint kConfigAttributes[] = {
    EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_ALPHA_SIZE, 8,
    EGL_DEPTH_SIZE, 24, EGL_STENCIL_SIZE, 8,
    EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE, EGL_PBUFFER_BIT,
    EGL_NONE};

}  // namespace

struct Renderer::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  mjvScene scene;
  mjvOption option;
  mjrContext gpu;          // MuJoCo's GL resources for one model
  long world_serial = 0;   // the World the resources were made for
  int buffer_width = 0, buffer_height = 0;
  std::vector<unsigned char> rgb;
  std::vector<float> depth;

  // initialise and bind OpenGL on a display; false (with the display terminated) if it fails
  bool TryDisplay(EGLDisplay d, std::string* why) {
    if (d == EGL_NO_DISPLAY) {
      *why = "no display (eglGetError " + Hex(eglGetError()) + ")";
      return false;
    }
    EGLint major = 0, minor = 0;
    if (!eglInitialize(d, &major, &minor)) {
      *why = "eglInitialize (eglGetError " + Hex(eglGetError()) + ")";
      return false;
    }
    EGLConfig config;
    EGLint count = 0;
    if (!eglChooseConfig(d, kConfigAttributes, &config, 1, &count) || count < 1) {
      *why = "eglChooseConfig found no RGBA8/depth24 pbuffer config (eglGetError " +
             Hex(eglGetError()) + ")";
      eglTerminate(d);
      return false;
    }
    // MuJoCo 2.2 draws with the fixed-function pipeline: desktop OpenGL, compatibility profile
    if (!eglBindAPI(EGL_OPENGL_API)) {
      *why = "eglBindAPI(EGL_OPENGL_API) (eglGetError " + Hex(eglGetError()) + ")";
      eglTerminate(d);
      return false;
    }
    EGLContext c = eglCreateContext(d, config, EGL_NO_CONTEXT, nullptr);
    if (c == EGL_NO_CONTEXT) {
      *why = "eglCreateContext (eglGetError " + Hex(eglGetError()) + ")";
      eglTerminate(d);
      return false;
    }
    if (!eglMakeCurrent(d, EGL_NO_SURFACE, EGL_NO_SURFACE, c)) {
      *why = "eglMakeCurrent without a surface (eglGetError " + Hex(eglGetError()) + ")";
      eglDestroyContext(d, c);
      eglTerminate(d);
      return false;
    }
    display = d;
    context = c;
    return true;
  }
};

Renderer::Renderer(const RenderOptions& options) : options_(options), impl_(new Impl) {
  ValidateConfig(options_);
  if (renderer_alive.exchange(true)) {
    throw std::logic_error("only one Renderer may exist per process");
  }
  // llvmpipe rasterises in the calling thread with LP_NUM_THREADS=0, measured fastest for
  // one worker process per core; an explicit setting by the user wins
  setenv("LP_NUM_THREADS", "0", /*overwrite=*/0);

  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  const char* client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  std::string attempts;

  // 1. the device platform: hardware devices before Mesa's software device
  if (get_platform_display && HasExtension(client_ext, "EGL_EXT_platform_device")) {
    auto query_devices =
        reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    auto query_device_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
        eglGetProcAddress("eglQueryDeviceStringEXT"));
    EGLDeviceEXT devices[16];
    EGLint n = 0;
    if (query_devices && query_devices(16, devices, &n) && n > 0) {
      std::vector<EGLDeviceEXT> ordered;
      for (int pass = 0; pass < 2; ++pass) {
        for (int i = 0; i < n; ++i) {
          const char* ext =
              query_device_string ? query_device_string(devices[i], EGL_EXTENSIONS) : nullptr;
          const bool software = HasExtension(ext, "EGL_MESA_device_software");
          if (software == (pass == 1)) ordered.push_back(devices[i]);
        }
      }
      for (size_t i = 0; i < ordered.size() && impl_->display == EGL_NO_DISPLAY; ++i) {
        std::string why;
        if (impl_->TryDisplay(
                get_platform_display(EGL_PLATFORM_DEVICE_EXT, ordered[i], nullptr), &why)) {
          egl_platform_ = "device";
        } else {
          attempts += "device " + std::to_string(i) + ": " + why + "; ";
        }
      }
    } else {
      attempts += "eglQueryDevicesEXT found no device; ";
    }
  } else {
    attempts += "no EGL_EXT_platform_device; ";
  }
  // 2. Mesa's surfaceless platform
  if (impl_->display == EGL_NO_DISPLAY && get_platform_display &&
      HasExtension(client_ext, "EGL_MESA_platform_surfaceless")) {
    std::string why;
    if (impl_->TryDisplay(
            get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr),
            &why)) {
      egl_platform_ = "surfaceless";
    } else {
      attempts += "surfaceless: " + why + "; ";
    }
  }
  if (impl_->display == EGL_NO_DISPLAY) {
    renderer_alive = false;
    if (attempts.size() >= 2) attempts.resize(attempts.size() - 2);
    throw EnvironmentError("EGL: no usable display (" + attempts + ")");
  }
  auto gl_string = [](GLenum name) {
    const GLubyte* s = glGetString(name);
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string("unknown");
  };
  gl_vendor_ = gl_string(GL_VENDOR);
  gl_renderer_ = gl_string(GL_RENDERER);
  gl_version_ = gl_string(GL_VERSION);

  mjv_defaultScene(&impl_->scene);
  mjv_defaultOption(&impl_->option);
  mjr_defaultContext(&impl_->gpu);
}

Renderer::~Renderer() {
  mjr_freeContext(&impl_->gpu);
  mjv_freeScene(&impl_->scene);
  if (impl_->display != EGL_NO_DISPLAY) {
    eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(impl_->display, impl_->context);
    eglTerminate(impl_->display);
  }
  renderer_alive = false;
}

// (re)make MuJoCo's GL resources when the world changes: the offscreen buffer is sized
// from the model's visual settings at mjr_makeContext time (2.2.2 cannot resize it)
void Renderer::PrepareFor(World& world) {
  if (impl_->world_serial == world.serial() && impl_->buffer_width == options_.width &&
      impl_->buffer_height == options_.height) {
    return;
  }
  mjModel* m = world.mutable_model();
  m->vis.global.offwidth = options_.width;
  m->vis.global.offheight = options_.height;
  m->vis.quality.offsamples = options_.multisamples;
  mjr_freeContext(&impl_->gpu);
  mjv_freeScene(&impl_->scene);
  mjv_makeScene(m, &impl_->scene, 2000);
  mjr_makeContext(m, &impl_->gpu, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &impl_->gpu);
  if (impl_->gpu.currentBuffer != mjFB_OFFSCREEN) {
    throw EnvironmentError("GL: offscreen framebuffer unavailable (" + gl_renderer_ + ")");
  }
  if (impl_->gpu.offWidth < options_.width || impl_->gpu.offHeight < options_.height) {
    throw EnvironmentError("GL: offscreen buffer is " + std::to_string(impl_->gpu.offWidth) +
                           "x" + std::to_string(impl_->gpu.offHeight) + ", need " +
                           std::to_string(options_.width) + "x" +
                           std::to_string(options_.height));
  }
  impl_->world_serial = world.serial();
  impl_->buffer_width = options_.width;
  impl_->buffer_height = options_.height;
  impl_->rgb.resize(3 * options_.width * options_.height);
  impl_->depth.resize(options_.width * options_.height);
}

RenderedView Renderer::Render(World& world, int camera_id, bool with_depth) {
  return Draw(world, camera_id, cv::Rect(0, 0, options_.width, options_.height), with_depth);
}

RenderedView Renderer::RenderWindow(World& world, int camera_id, const cv::Rect& window) {
  if (window.width < 1 || window.height < 1 || window.x < 0 || window.y < 0 ||
      window.x + window.width > options_.width || window.y + window.height > options_.height) {
    throw std::out_of_range("render window " + std::to_string(window.width) + "x" +
                            std::to_string(window.height) + " at (" + std::to_string(window.x) + ", " +
                            std::to_string(window.y) + ") leaves the " + std::to_string(options_.width) +
                            "x" + std::to_string(options_.height) + " image");
  }
  return Draw(world, camera_id, window, /*with_depth=*/false);
}

RenderedView Renderer::Draw(World& world, int camera_id, const cv::Rect& window, bool with_depth) {
  PrepareFor(world);
  const mjModel* m = world.model();
  if (camera_id < 0 || camera_id >= m->ncam) {
    throw std::out_of_range("camera id " + std::to_string(camera_id) + " out of range");
  }
  const auto t0 = std::chrono::steady_clock::now();
  mjvCamera camera;
  mjv_defaultCamera(&camera);
  camera.type = mjCAMERA_FIXED;
  camera.fixedcamid = camera_id;
  mjv_updateScene(m, world.mutable_data(), &impl_->option, nullptr, &camera, mjCAT_ALL,
                  &impl_->scene);
  impl_->scene.flags[mjRND_SHADOW] = options_.shadows ? 1 : 0;
  const int W = options_.width, H = options_.height;
  const int w = window.width, h = window.height;
  if (w != W || h != H) {
    // the window's own frustum: rows y0..y0+h and columns x0..x0+w of the full one, whose
    // pixels are (top − bottom)/H frustum units wide; mjr_render takes the frustum's width
    // from the viewport's aspect, about frustum_center
    for (mjvGLCamera& gl : impl_->scene.camera) {
      const double pixel = (gl.frustum_top - gl.frustum_bottom) / H;
      const double left = gl.frustum_center - 0.5 * W * pixel;
      const double top = gl.frustum_top;
      gl.frustum_center = static_cast<float>(left + (window.x + 0.5 * w) * pixel);
      gl.frustum_top = static_cast<float>(top - window.y * pixel);
      gl.frustum_bottom = static_cast<float>(top - (window.y + h) * pixel);
    }
  }
  const mjrRect viewport = {0, 0, w, h};
  mjr_render(viewport, &impl_->scene, &impl_->gpu);
  mjr_readPixels(impl_->rgb.data(), with_depth ? impl_->depth.data() : nullptr, viewport,
                 &impl_->gpu);
  raw_render_ms_ +=
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  // GL rows run bottom-up and RGB: flip and swap once here so every image is top row
  // first, in OpenCV's BGR
  RenderedView view;
  const cv::Mat rgb(h, w, CV_8UC3, impl_->rgb.data());
  cv::Mat flipped;
  cv::flip(rgb, flipped, 0);
  cv::cvtColor(flipped, view.bgr, cv::COLOR_RGB2BGR);
  if (with_depth) {
    // the depth buffer is non-linear in [0, 1]: z = near / (1 − d (1 − near/far))
    const double extent = m->stat.extent;
    const double near = m->vis.map.znear * extent;
    const double far = m->vis.map.zfar * extent;
    view.depth_m.create(h, w, CV_32F);
    for (int r = 0; r < h; ++r) {
      const float* src = impl_->depth.data() + w * (h - 1 - r);
      float* dst = view.depth_m.ptr<float>(r);
      for (int c = 0; c < w; ++c) {
        dst[c] = static_cast<float>(near / (1.0 - src[c] * (1.0 - near / far)));
      }
    }
  }
  return view;
}

}  // namespace servobench
