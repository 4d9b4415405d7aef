// `servobench bench`: Google Benchmark timings of the stages of a control cycle, on the
// machine at hand (llvmpipe where there is no GPU). Arguments after `bench` go to Google
// Benchmark (--benchmark_filter=Render, --benchmark_format=json, ...).

#include "benchmarks/microbenchmarks.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>

#include "bench/record_store.h"
#include "bench/run_record.h"
#include "bench/sweep.h"
#include "bench/sweep_spec.h"
#include "controllers/external.h"
#include "controllers/registry.h"
#include "harness/blob_observation.h"
#include "harness/calibration.h"
#include "harness/episode.h"
#include "harness/errors.h"
#include "harness/renderer.h"
#include "harness/scenes.h"
#include "harness/world.h"
#include "perception/blob_tracker.h"
#include "perception/board.h"
#include "perception/half_ellipse.h"
#include "perception/lines.h"
#include "perception/windowed_blobs.h"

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

// the same view through the windowed detector, primed with one frame: a servo cycle's
// perception while the blobs stay in their window (its size in the label)
void BM_TrackBlobsWindowed(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = w * 3 / 4;
  std::unique_ptr<World> world = Pliers();
  const cv::Mat image = RendererOfSize(w, h).Render(*world, world->CameraId("eye_in_hand_left")).bgr;
  WindowedBlobDetector detector{BlobOptions()};
  detector.Detect(image);
  for (auto _ : state) benchmark::DoNotOptimize(detector.Detect(image));
  if (!detector.windowed()) {
    state.SkipWithError("the detector searched the whole image");
    return;
  }
  const cv::Rect& window = detector.window();
  state.SetLabel("window " + std::to_string(window.width) + "x" + std::to_string(window.height) + ", " +
                 std::to_string(100 * window.area() / (w * h)) + "% of the image");
}
BENCHMARK(BM_TrackBlobsWindowed)->Arg(320)->Arg(640)->Unit(benchmark::kMicrosecond);

// what the blob laws see at the pliers' home pose: both views' blobs, stereo estimates
struct HomeView {
  StereoCalibration calibration;
  std::vector<Blob> left, right;
};
HomeView PliersHomeView() {
  std::unique_ptr<World> world = Pliers();
  Renderer& renderer = RendererOfSize(320, 240);
  const RigInfo& rig = FindRig(FindScene("pliers"), "eye_in_hand");
  HomeView v;
  v.left = CanonicalOrder(DetectBlobs(renderer.Render(*world, world->CameraId(rig.left_camera)).bgr, {}));
  v.right = CanonicalOrder(DetectBlobs(renderer.Render(*world, world->CameraId(rig.right_camera)).bgr, {}));
  v.calibration = TrueCalibration(*world, rig, "eye_in_hand_E", 320, 240);
  return v;
}

void BM_ControlLaw(benchmark::State& state) {
  const HomeView view = PliersHomeView();
  const std::vector<Blob>&l = view.left, &r = view.right;
  const StereoCalibration& cal = view.calibration;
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

// an external law's round trip per cycle: the observation line out, the twist line back,
// against a trivial Python controller that parses each line and answers a zero twist
void BM_ExternalRoundTrip(benchmark::State& state) {
  const HomeView view = PliersHomeView();
  const StereoCalibration& cal = view.calibration;
  const StereoBlobObservation o = MakeStereoBlobObservation(view.left, view.right, cal);
  ExternalController::Params params;
  params.command =
      "/usr/bin/python3 -c 'import json, sys\n"
      "sys.stdin.readline(); print(json.dumps({\"protocol\": \"servobench.controller/1\"}), flush=True)\n"
      "for line in sys.stdin: json.loads(line); print(\"{\\\"twist_E\\\": [0, 0, 0, 0, 0, 0]}\", flush=True)'";
  SetCommandPolicy({params.command}, false);   // the benchmark's own law, as --command allows one
  ExternalController law(params, 1.0 / 30);
  for (auto _ : state) benchmark::DoNotOptimize(law.Compute(o, o, cal).twist_E);
  state.SetLabel("trivial Python controller (json.loads per line), 2 blobs");
}
BENCHMARK(BM_ExternalRoundTrip)->Unit(benchmark::kMicrosecond);

// protocol 2's round trip with a stereo pair of images (0: none, the image-less round trip
// of the same protocol), against a Python law that maps the frames (python/
// servobench_client.py), views both images as numpy arrays, and answers a zero twist
void BM_ExternalRoundTripImages(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = w * 3 / 4;
  const HomeView view = PliersHomeView();
  StereoBlobObservation o = MakeStereoBlobObservation(view.left, view.right, view.calibration);
  if (w > 0) {
    for (int c = 0; c < 2; ++c) {
      cv::Mat image(h, w, CV_8UC3);
      cv::randu(image, 0, 255);
      o.images.push_back(image);
    }
  }
  ExternalController::Params params;
  params.protocol = 2;
  params.images = w > 0;
  params.command = "/usr/bin/python3 -c 'import sys; sys.path.insert(0, \"" SERVOBENCH_SOURCE_DIR "/python\")\n"
                   "from servobench_client import Client\n"
                   "c = Client()\n"
                   "for o in c.observations(): [i.shape for i in (o.images or [])]; c.reply([0] * 6)'";
  SetCommandPolicy({params.command}, false);   // the benchmark's own law, as --command allows one
  ExternalController law(params, 1.0 / 30);
  for (auto _ : state) benchmark::DoNotOptimize(law.Compute(o, o, view.calibration).twist_E);
  state.SetLabel(w > 0 ? "protocol 2, 2x" + std::to_string(w) + "x" + std::to_string(h) + " RGB in shared memory"
                       : "protocol 2, no images");
}
BENCHMARK(BM_ExternalRoundTripImages)->Arg(0)->Arg(320)->Arg(640)->Unit(benchmark::kMicrosecond);

// the textured poster's raw render at 640x480, without and with 4x MSAA, for the frames
// per second other benchmarks quote
void BM_RenderPoster(benchmark::State& state) {
  const int multisamples = static_cast<int>(state.range(0));
  Renderer& renderer = RendererOfSize(640, 480, multisamples);
  std::unique_ptr<World> world = World::Load(ModelPath(FindScene("poster_free_camera")));
  world->ResetToKeyframe("home");
  const int camera = world->CameraId("free_camera_mono");
  for (int i = 0; i < 20; ++i) renderer.Render(*world, camera);
  const double raw0 = renderer.raw_render_ms();
  int64_t frames = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(renderer.Render(*world, camera).bgr.data);
    ++frames;
  }
  state.counters["raw_render_ms"] = (renderer.raw_render_ms() - raw0) / std::max<int64_t>(1, frames);
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.SetLabel("poster, 640x480" + std::string(multisamples ? ", 4x MSAA, " : ", no MSAA, ") + renderer.gl_renderer());
}
BENCHMARK(BM_RenderPoster)->Arg(0)->Arg(4)->Unit(benchmark::kMillisecond);

void BM_PhysicsStep(benchmark::State& state) {
  std::unique_ptr<World> world = World::Load(ModelPath(FindScene(state.range(0) ? "peg_in_hole" : "pliers")));
  world->ResetToKeyframe("home");
  for (auto _ : state) world->Step(1);
  state.SetLabel(state.range(0) ? "peg_in_hole" : "pliers");
}
BENCHMARK(BM_PhysicsStep)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// A scene's world for an episode: compiled from its MJCF (World::Load, what every episode
// paid before models were compiled once) against a copy of the model compiled once
// (World::Compiled, what the loop does: range 1); per scene (range 0: pliers, dots,
// peg_in_hole)
void BM_SceneWorld(benchmark::State& state) {
  const char* scenes[] = {"pliers", "dots", "peg_in_hole"};
  const std::string path = ModelPath(FindScene(scenes[state.range(0)]));
  if (state.range(1)) World::Compiled(path);   // the one compile, before the timing
  for (auto _ : state) {
    if (state.range(1)) {
      benchmark::DoNotOptimize(World::Compiled(path));
    } else {
      benchmark::DoNotOptimize(World::Load(path));
    }
  }
  state.SetLabel(std::string(scenes[state.range(0)]) + (state.range(1) ? ", compiled once" : ", compiled each time"));
}
BENCHMARK(BM_SceneWorld)->ArgsProduct({{0, 1, 2}, {0, 1}})->Unit(benchmark::kMillisecond);

// Short ideal episodes (15 cycles of the free camera, and of the pliers), one after another
// as a sweep's worker runs them: episodes per second
void BM_ShortIdealEpisodes(benchmark::State& state) {
  const char* scenario = state.range(0) ? "pliers" : "free_camera";
  EpisodeConfig config = DefaultEpisodeConfig(scenario, state.range(0) ? "blob2d" : "");
  config.episode.perception = "ideal";
  config.episode.timeout_s = 0.5;
  for (auto _ : state) benchmark::DoNotOptimize(RunEpisode(config, nullptr));
  state.counters["episodes_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(std::string(scenario) + ", ideal, 15 cycles");
}
BENCHMARK(BM_ShortIdealEpisodes)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// the head scenarios' stages: a head view as they render it (1280x960, 4x MSAA), the
// board with its holes, the round rim's lower half ellipse and the standing cuboid's
// bottom edge
std::unique_ptr<World> PegBoard() {
  std::unique_ptr<World> world = World::Load(ModelPath(FindScene("peg_in_hole")));
  world->ResetToKeyframe("home");
  return world;
}

// the whole view, or (range 0 > 0) a window of that width (3:4) around the board's centre
// at full resolution, as the head servos render it
void BM_RenderHeadView(benchmark::State& state) {
  Renderer& renderer = RendererOfSize(1280, 960, 4);
  std::unique_ptr<World> world = PegBoard();
  const int camera = world->CameraId("head_left");
  const int w = static_cast<int>(state.range(0));
  const cv::Rect window = w ? cv::Rect(640 - w / 2, 480 - w * 3 / 8, w, w * 3 / 4) : cv::Rect(0, 0, 1280, 960);
  for (int i = 0; i < 10; ++i) renderer.RenderWindow(*world, camera, window);
  for (auto _ : state) benchmark::DoNotOptimize(renderer.RenderWindow(*world, camera, window).bgr.data);
  state.SetLabel(renderer.gl_renderer() + ", 1280x960, 4x MSAA" +
                 (w ? ", a " + std::to_string(window.width) + "x" + std::to_string(window.height) + " window" : ""));
}
BENCHMARK(BM_RenderHeadView)->Arg(0)->Arg(320)->Arg(160)->Unit(benchmark::kMillisecond);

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

// A whole rendered episode of each scenario through the one loop, as a sweep runs it: the
// cycle's wall time and its stages per cycle, and the cycle over the raw renders (MuJoCo's
// scene update, draw and readback) of the views that cycle rendered, measured in the same
// cycles. One episode first, untimed, so llvmpipe's shaders are compiled.
struct CycleCase {
  const char* label;
  Json config;
};
Json PosterStereo(const Json& controller) {
  return {{"scenario", "poster"},
          {"controller", controller},
          {"episode", {{"width", 640}, {"height", 480}, {"max_cycles_per_phase", 60}}},
          {"scenario_params", {{"camera", "stereo"}, {"start", {{"t_m", {0.01, -0.01, 0.51}}, {"thetau_deg", {1, -1, 3}}}}}}};
}
const std::vector<CycleCase>& CycleCases() {
  static const std::vector<CycleCase> cases = {
      {"pliers, blob3d at the paper's gains, coarse calibration",
       {{"scenario", "pliers"},
        {"controller", {{"name", "blob3d"}, {"gains", {0.025, 0.025, 0.025, 0.0025, 0.0025, 0.0025}}}}}},
      {"dots, point_ibvs, stereo rig on the arm", {{"scenario", "dots"}, {"controller", {{"name", "point_ibvs"}}}}},
      {"free_camera, point_ibvs, mono", {{"scenario", "free_camera"}, {"controller", {{"name", "point_ibvs"}}}}},
      {"optical_axis, both cameras", {{"scenario", "optical_axis"}}},
      {"inspection, cylinder", {{"scenario", "inspection"}}},
      {"peg_in_hole, cylinder into the circle", {{"scenario", "peg_in_hole"}, {"scenario_params", {{"peg", "cylinder"}, {"hole", "circle"}}}}},
      {"peg_in_hole, cuboid into the rectangle", {{"scenario", "peg_in_hole"}, {"scenario_params", {{"peg", "cuboid"}, {"hole", "rectangle"}}}}},
      // the image laws on the textured poster, the stereo rig at 640x480, 60 cycles each
      {"poster, feature_ibvs orb, stereo", PosterStereo({{"name", "feature_ibvs"}, {"detector", "orb"}, {"cameras", "stereo"}})},
      {"poster, feature_ibvs akaze, stereo", PosterStereo({{"name", "feature_ibvs"}, {"detector", "akaze"}, {"cameras", "stereo"}})},
      {"poster, feature_ibvs sift, stereo", PosterStereo({{"name", "feature_ibvs"}, {"detector", "sift"}, {"cameras", "stereo"}})},
      {"poster, photometric, stereo", PosterStereo({{"name", "photometric"}, {"cameras", "stereo"}})},
  };
  return cases;
}

void BM_ScenarioCycle(benchmark::State& state) {
  const CycleCase& c = CycleCases().at(state.range(0));
  const EpisodeConfig config = EpisodeConfigFromJson(c.config);
  const LoopConfig& L = config.episode;
  Renderer& renderer = RendererOfSize(L.width, L.height, L.multisamples);
  RunEpisode(config, renderer);   // warm-up
  StageTimes sum;
  double cycles = 0, episodes = 0;
  std::string reason;
  for (auto _ : state) {
    const EpisodeRecord r = RunEpisode(config, renderer);
    for (const CycleRecord& k : r.trace) {
      sum.cycle_ms += k.times.cycle_ms;
      sum.render_ms += k.times.render_ms;
      sum.raw_render_ms += k.times.raw_render_ms;
      sum.perception_ms += k.times.perception_ms;
      sum.control_ms += k.times.control_ms;
      sum.physics_ms += k.times.physics_ms;
    }
    cycles += r.trace.size();
    episodes += 1;
    reason = r.metrics.reason;
  }
  const double n = std::max(1.0, cycles);
  state.counters["cycles"] = cycles / std::max(1.0, episodes);
  state.counters["cycle_ms"] = sum.cycle_ms / n;
  state.counters["render_ms"] = sum.render_ms / n;
  state.counters["raw_render_ms"] = sum.raw_render_ms / n;
  state.counters["perception_ms"] = sum.perception_ms / n;
  state.counters["control_ms"] = sum.control_ms / n;
  state.counters["physics_ms"] = sum.physics_ms / n;
  state.counters["cycles_per_s"] = sum.cycle_ms > 0 ? 1e3 * cycles / sum.cycle_ms : 0;
  state.counters["cycle_over_raw_render"] = sum.raw_render_ms > 0 ? sum.cycle_ms / sum.raw_render_ms : 0;
  state.SetLabel(std::string(c.label) + ", " + std::to_string(L.width) + "x" + std::to_string(L.height) +
                 (L.multisamples ? " " + std::to_string(L.multisamples) + "x MSAA" : "") + ", " + reason + ", " +
                 renderer.gl_renderer());
}
BENCHMARK(BM_ScenarioCycle)->DenseRange(0, 10)->Iterations(1)->Unit(benchmark::kSecond);

// `servobench summary` over N synthetic records of a 40-group pliers spec (20 laws x 2
// noise levels x 50 sampled starts x N/2000 seeds), in either layout: what a cluster-scale sweep costs to
// summarise. The records have a real record's fields and size (about 4 KB); writing them
// is not timed.
std::string SyntheticSweep(int n, RecordLayout layout) {
  const std::string dir = "/tmp/servobench-bench-summary-" + std::to_string(getpid()) + "-" +
                          (layout == RecordLayout::kFiles ? "files" : "jsonl");
  std::filesystem::remove_all(dir);
  const nlohmann::json spec_json = {
      {"format", 1},
      {"name", "synthetic"},
      {"scenario", "pliers"},
      {"controllers",
       {{{"name", "blob2d"}, {"gains", {{"from", 0.05}, {"to", 1.0}, {"count", 10}}}},
        {{"name", "blob3d"},
         {"gains", {{"base", {0.025, 0.025, 0.025, 0.0025, 0.0025, 0.0025}},
                    {"scale", {{"from", 1}, {"to", 32}, {"count", 10}, {"spacing", "log"}}}}}}}},
      {"calibration", {"coarse", {{"name", "coarse-x2"}, {"focal_rel", 0.04}, {"principal_px", 4}}}},
      {"start", {{"sampled", {{"count", 50}}}}},
      {"repetitions", std::max(1, n / 2000)}};
  const SweepSpec spec = ParseSweepSpec(spec_json, CodeVersion());
  std::filesystem::create_directories(dir);
  WriteFileAtomically(dir + "/spec.json", spec_json.dump(2) + "\n");
  RecordWriter writer(dir, layout, "shard-0-of-1", /*durable=*/false);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  nlohmann::json filler = nlohmann::json::array();   // the calibrations and desired features' size
  for (int i = 0; i < 25; ++i) filler.push_back(u(rng));
  // a real record's metadata (RunMetadata needs a renderer): the build, versions, GL, machine
  const nlohmann::json metadata = {
      {"build", BuildInfo()}, {"git_commit", BuildInfo()["commit"]}, {"mujoco_version", "2.2.2"},
      {"servobench_version", "0.1.0"}, {"started_utc", "2026-12-16T17:43:59Z"},
      {"gl", {{"egl_platform", "device"}, {"renderer", "llvmpipe (LLVM 15.0.6, 256 bits)"},
              {"vendor", "Mesa/X.org"}, {"version", "4.5 (Compatibility Profile) Mesa 22.3.6"}}},
      {"machine", {{"cores", 2}, {"cpu", "AMD EPYC"}, {"hostname", "vm"}}}};
  for (const SweepEpisode& e : spec.episodes) {
    const bool converged = u(rng) < 0.9;
    nlohmann::json metrics = {{"converged", converged}, {"reason", converged ? "converged" : "max_iterations"},
                              {"reason_detail", "synthetic"}, {"iterations", int(20 + 200 * u(rng))},
                              {"sim_time_s", 5 * u(rng)}};
    for (const char* k : {"final_feature_error_px", "final_feature_error_deg", "final_position_error_mm",
                          "final_rotation_error_deg", "path_length_m", "image_straightness",
                          "image_max_deviation", "initial_feature_error_px", "max_condition",
                          "peak_linear_velocity_mps", "peak_angular_velocity_radps"}) {
      metrics[k] = u(rng);
    }
    nlohmann::json record = {{"schema", "servobench.episode/2"}, {"id", e.id}, {"index", e.index},
                             {"config", EpisodeConfigToJson(e.config)}, {"metrics", metrics},
                             {"timings", {{"wall_time_s", u(rng)}}}, {"metadata", metadata},
                             {"start", filler}, {"calibration", {{"left", filler}, {"right", filler}}},
                             {"desired", filler}};
    writer.Write(e.id, record);
  }
  return dir;
}

// The summary is `servobench summary DIR`, a process of its own (started once the records
// are written), timed from here, and its peak resident memory (getrusage of the child)
// reported as peak_rss_mb: what a node running workers beside it must leave the summary
// (the target is at most 300 MB for 10^5 records).
void BM_Summary(benchmark::State& state) {
  const RecordLayout layout = state.range(1) ? RecordLayout::kJsonLines : RecordLayout::kFiles;
  const std::string dir = SyntheticSweep(static_cast<int>(state.range(0)), layout);
  double peak_mb = 0;
  for (auto _ : state) {
    std::string exe = "/proc/self/exe", command = "summary", folder = dir;
    char* argv[] = {exe.data(), command.data(), folder.data(), nullptr};
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    pid_t pid = -1;
    const int spawned = posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv, environ);
    posix_spawn_file_actions_destroy(&actions);
    if (spawned != 0) {
      state.SkipWithError("cannot start servobench summary");
      break;
    }
    int status = 0;
    rusage usage{};
    wait4(pid, &status, 0, &usage);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) state.SkipWithError("the summary failed");
    peak_mb = usage.ru_maxrss / 1024.0;   // KiB
  }
  std::filesystem::remove_all(dir);
  state.counters["peak_rss_mb"] = peak_mb;
  state.SetLabel(std::to_string(state.range(0)) + " synthetic records, " +
                 (layout == RecordLayout::kFiles ? "files: episodes/<id>.json" : "jsonl: one records file") +
                 "; the summary's own process");
}
BENCHMARK(BM_Summary)->Args({100000, 0})->Args({100000, 1})->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace

int RunMicrobenchmarks(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  TheRenderer().reset();
  return 0;
}

namespace {

// runs a program to its end (its output is this process's) and returns its exit status, or
// -1 where it could not start or did not exit
int RunProgram(std::vector<std::string> words, bool quiet) {
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (quiet) {
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  }
  pid_t pid = 0;
  const int failed = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (failed) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) != pid || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

}  // namespace

int RunPythonBenchmark(const std::vector<std::string>& flags) {
  constexpr const char* kPython = "/usr/bin/python3";   // Debian's, where pybind11 built the module
  if (RunProgram({kPython, "-c", "import servobench"}, true) != 0) {
    throw EnvironmentError(std::string("bench --python: ") + kPython +
                           " cannot import servobench (build it with pybind11-dev and install it: "
                           "cmake --install build --component python, or set PYTHONPATH to BUILD/python)");
  }
  std::vector<std::string> words = {kPython, "-m", "servobench", "bench"};
  words.insert(words.end(), flags.begin(), flags.end());
  const int status = RunProgram(words, false);
  return status < 0 ? 4 : status;
}

}  // namespace servobench
