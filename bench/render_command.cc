#include "bench/render_command.h"

#include <filesystem>
#include <system_error>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "bench/run_record.h"
#include "config/json_archive.h"
#include "harness/camera.h"
#include "harness/errors.h"
#include "harness/renderer.h"
#include "harness/scenes.h"
#include "harness/world.h"

namespace servobench {
namespace fs = std::filesystem;
namespace {

nlohmann::json CameraJson(const CameraModel& c) {
  const PinholeIntrinsics& k = c.intrinsics;
  nlohmann::json rotation = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) {
    rotation.push_back({c.X_WC.linear()(r, 0), c.X_WC.linear()(r, 1), c.X_WC.linear()(r, 2)});
  }
  const Eigen::Vector3d t = c.X_WC.translation();
  return {
      {"name", c.name},
      {"intrinsics",
       {{"width", k.width}, {"height", k.height}, {"fu", k.fu}, {"fv", k.fv}, {"u0", k.u0},
        {"v0", k.v0}, {"fovy_deg", k.FovyDeg()}}},
      {"X_WC", {{"rotation", rotation}, {"translation", {t.x(), t.y(), t.z()}}}},
  };
}

cv::Mat DepthMillimetres(const cv::Mat& depth_m) {
  cv::Mat mm;
  // saturate_cast clamps to [0, 65535]: the background beyond 65.5 m reads 65535
  depth_m.convertTo(mm, CV_16U, 1000.0);
  return mm;
}

// writes files through temporary names; on any failure removes every file it wrote
class AtomicWriter {
 public:
  explicit AtomicWriter(fs::path dir) : dir_(std::move(dir)) {}
  ~AtomicWriter() {
    if (committed_) return;
    std::error_code ignored;
    for (const fs::path& p : written_) fs::remove(p, ignored);
  }
  void Image(const std::string& name, const cv::Mat& image) {
    const fs::path tmp = dir_ / (".tmp-" + name);
    bool ok = false;
    try {
      ok = cv::imwrite(tmp.string(), image);
    } catch (const cv::Exception& e) {
      ok = false;
    }
    if (!ok) throw EnvironmentError("cannot write '" + tmp.string() + "'");
    Commit(tmp, name);
  }
  void Text(const std::string& name, const std::string& text) {
    WriteFileAtomically((dir_ / name).string(), text);
    written_.push_back(dir_ / name);
  }
  void Done() { committed_ = true; }

 private:
  void Commit(const fs::path& tmp, const std::string& name) {
    written_.push_back(tmp);
    std::error_code ec;
    fs::rename(tmp, dir_ / name, ec);
    if (ec) throw EnvironmentError("cannot rename '" + tmp.string() + "': " + ec.message());
    written_.back() = dir_ / name;
  }
  fs::path dir_;
  std::vector<fs::path> written_;
  bool committed_ = false;
};

}  // namespace

void RenderRigTo(World& world, Renderer& renderer, const RigInfo& rig, bool depth,
                 const std::string& out_dir, nlohmann::json metadata) {
  const int w = renderer.options().width, h = renderer.options().height;
  // render everything first: a failure here leaves nothing behind
  const RenderedView left = renderer.Render(world, world.CameraId(rig.left_camera), depth);
  const RenderedView right = renderer.Render(world, world.CameraId(rig.right_camera), depth);
  metadata["rig"] = rig.name;
  metadata["cameras"] = {{"left", CameraJson(ReadCamera(world, rig.left_camera, w, h))},
                         {"right", CameraJson(ReadCamera(world, rig.right_camera, w, h))}};
  metadata["frame_convention"] = "OpenCV camera frame: x right, y down, z along the optical axis";
  metadata["renderer"] = {{"egl_platform", renderer.egl_platform()},
                          {"gl_vendor", renderer.gl_vendor()},
                          {"gl_renderer", renderer.gl_renderer()},
                          {"gl_version", renderer.gl_version()},
                          {"shadows", renderer.options().shadows},
                          {"multisamples", renderer.options().multisamples}};
  metadata["files"] = {{"left", "left.png"}, {"right", "right.png"}};
  if (depth) {
    metadata["files"]["left_depth"] = "left_depth.png";
    metadata["files"]["right_depth"] = "right_depth.png";
    metadata["depth_unit"] = "mm, 16-bit PNG, along the optical axis";
  }

  const fs::path dir(out_dir);
  const bool created = !fs::exists(dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw EnvironmentError("cannot create output folder '" + out_dir + "'" +
                           (ec ? ": " + ec.message() : std::string()));
  }
  try {
    AtomicWriter writer(dir);
    writer.Image("left.png", left.bgr);
    writer.Image("right.png", right.bgr);
    if (depth) {
      writer.Image("left_depth.png", DepthMillimetres(left.depth_m));
      writer.Image("right_depth.png", DepthMillimetres(right.depth_m));
    }
    writer.Text("cameras.json", metadata.dump(2) + "\n");
    writer.Done();
  } catch (...) {
    if (created) fs::remove_all(dir, ec);
    throw;
  }
}

void RunRenderCommand(const RenderCommandOptions& options) {
  RenderOptions render_options;
  render_options.width = options.width;
  render_options.height = options.height;
  render_options.shadows = options.shadows;
  render_options.multisamples = options.multisamples;
  ValidateConfig(render_options);
  if (options.out_dir.empty()) throw UsageError("--out is required");
  const SceneInfo& scene = FindScene(options.scene);
  const RigInfo& rig = FindRig(scene, options.rig);

  std::unique_ptr<World> world = World::Load(ModelPath(scene));
  world->ResetToKeyframe(scene.keyframe);
  Renderer renderer(render_options);
  nlohmann::json metadata = {
      {"scene", scene.name}, {"model", scene.model}, {"keyframe", scene.keyframe}};
  RenderRigTo(*world, renderer, rig, options.depth, options.out_dir, std::move(metadata));
}

}  // namespace servobench
