// `servobench bench`: Google Benchmark timings of the stages of a control cycle, on the
// machine at hand (llvmpipe where there is no GPU). Arguments after `bench` go to Google
// Benchmark (--benchmark_filter=Render, --benchmark_format=json, ...).

#include "bench/microbenchmarks.h"

#include <memory>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>

#include "controllers/registry.h"
#include "harness/blob_observation.h"
#include "harness/calibration.h"
#include "harness/renderer.h"
#include "harness/scenes.h"
#include "harness/world.h"
#include "perception/blob_tracker.h"
#include "perception/board.h"
#include "perception/half_ellipse.h"
#include "perception/lines.h"

namespace servobench {
namespace {

// one renderer per process, at the size the benchmark asks for (remade between sizes)
std::unique_ptr<Renderer>& TheRenderer() {
  static std::unique_ptr<Renderer> renderer;
  return renderer;
}
Renderer& RendererOfSize(int w, int h, int multisamples = 0) {
  std::unique_ptr<Renderer>& r = TheRenderer();
  if (!r || r->options().width != w || r->options().height != h ||
      r->options().multisamples != multisamples) {
    r.reset();
    RenderOptions o;
    o.width = w;
    o.height = h;
    o.multisamples = multisamples;
    r = std::make_unique<Renderer>(o);
  }
  return *r;
}

std::unique_ptr<World> Pliers() {
  std::unique_ptr<World> world = World::Load(ModelPath(FindScene("pliers")));
  world->ResetToKeyframe("home");
  return world;
}

void BM_RenderView(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = w * 3 / 4;
  Renderer& renderer = RendererOfSize(w, h);
  std::unique_ptr<World> world = Pliers();
  const int camera = world->CameraId("eye_in_hand_left");
  const bool depth = state.range(1) != 0;
  // llvmpipe compiles its shaders on the first frames: keep that out of the timing
  for (int i = 0; i < 20; ++i) renderer.Render(*world, camera, depth);
  for (auto _ : state) benchmark::DoNotOptimize(renderer.Render(*world, camera, depth).bgr.data);
  state.SetLabel(renderer.gl_renderer() + (depth ? ", with depth" : ""));
}
BENCHMARK(BM_RenderView)->Args({320, 0})->Args({320, 1})->Args({640, 0})->Unit(benchmark::kMillisecond);

void BM_DetectBlobs(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = w * 3 / 4;
  std::unique_ptr<World> world = Pliers();
  const cv::Mat image = RendererOfSize(w, h).Render(*world, world->CameraId("eye_in_hand_left")).bgr;
  const BlobOptions options;
  for (auto _ : state) benchmark::DoNotOptimize(DetectBlobs(image, options));
}
BENCHMARK(BM_DetectBlobs)->Arg(320)->Arg(640)->Unit(benchmark::kMicrosecond);

void BM_ControlLaw(benchmark::State& state) {
  std::unique_ptr<World> world = Pliers();
  Renderer& renderer = RendererOfSize(320, 240);
  const RigInfo& rig = FindRig(FindScene("pliers"), "eye_in_hand");
  const std::vector<Blob> l = CanonicalOrder(DetectBlobs(renderer.Render(*world, world->CameraId(rig.left_camera)).bgr, {}));
  const std::vector<Blob> r = CanonicalOrder(DetectBlobs(renderer.Render(*world, world->CameraId(rig.right_camera)).bgr, {}));
  const StereoCalibration cal = TrueCalibration(*world, rig, "eye_in_hand_E", 320, 240);
  const std::string name = state.range(0) == 2 ? "blob2d" : "blob3d";
  const auto& law = Controllers().Find(name);
  const std::unique_ptr<Controller> controller = law.make(law.defaults, 1.0 / 30);
  for (auto _ : state) {
    const StereoBlobObservation o = MakeStereoBlobObservation(l, r, cal);
    benchmark::DoNotOptimize(controller->Compute(o, o, cal).twist_E);
  }
  state.SetLabel(name + ", stereo estimates included");
}
BENCHMARK(BM_ControlLaw)->Arg(2)->Arg(3)->Unit(benchmark::kMicrosecond);

void BM_PhysicsStep(benchmark::State& state) {
  std::unique_ptr<World> world = World::Load(ModelPath(FindScene(state.range(0) ? "peg_in_hole" : "pliers")));
  world->ResetToKeyframe("home");
  for (auto _ : state) world->Step(1);
  state.SetLabel(state.range(0) ? "peg_in_hole" : "pliers");
}
BENCHMARK(BM_PhysicsStep)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// the head scenarios' stages: a head view as they render it (1280x960, 4x MSAA), the
// board with its holes, the round rim's lower half ellipse and the standing cuboid's
// bottom edge
std::unique_ptr<World> PegBoard() {
  std::unique_ptr<World> world = World::Load(ModelPath(FindScene("peg_in_hole")));
  world->ResetToKeyframe("home");
  return world;
}

void BM_RenderHeadView(benchmark::State& state) {
  Renderer& renderer = RendererOfSize(1280, 960, 4);
  std::unique_ptr<World> world = PegBoard();
  const int camera = world->CameraId("head_left");
  for (int i = 0; i < 10; ++i) renderer.Render(*world, camera);
  for (auto _ : state) benchmark::DoNotOptimize(renderer.Render(*world, camera).bgr.data);
  state.SetLabel(renderer.gl_renderer() + ", 1280x960, 4x MSAA");
}
BENCHMARK(BM_RenderHeadView)->Unit(benchmark::kMillisecond);

void BM_HeadPerception(benchmark::State& state) {
  std::unique_ptr<World> world = PegBoard();
  const cv::Mat image = RendererOfSize(1280, 960, 4).Render(*world, world->CameraId("head_left")).bgr;
  cv::Mat gray;
  cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  const BoardView board = FindBoard(image);
  const int stage = static_cast<int>(state.range(0));
  if (!board.found || board.holes.size() != 4) {
    state.SkipWithError("no board with four holes in the head's view");
    return;
  }
  const cv::Mat rim = HoleMask(board, 0);
  const cv::Mat cuboid = SegmentColor(image, ColorThresholds{18, 34, 100, 255, 40, 255});
  const Eigen::Vector2d normal = DownwardNormal(board.bottom_direction);
  for (auto _ : state) {
    if (stage == 0) benchmark::DoNotOptimize(FindBoard(image).holes.size());
    if (stage == 1) benchmark::DoNotOptimize(MeasureLowerHalfEllipse(rim, gray, normal).tangent);
    if (stage == 2) benchmark::DoNotOptimize(FindMaskBottomEdge(cuboid, gray).midpoint);
  }
  state.SetLabel(stage == 0 ? "board and holes" : stage == 1 ? "rim half ellipse + tangent point" : "cuboid bottom edge");
}
BENCHMARK(BM_HeadPerception)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace

int RunMicrobenchmarks(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  TheRenderer().reset();
  return 0;
}

}  // namespace servobench
