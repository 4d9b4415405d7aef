// Protocol servobench.controller/2 (controllers/external.h, python/servobench_client.py):
// - a Python law on images (examples/python_controller/photometric.py, numpy) runs in one
//   sweep beside the built-in image laws, and ends where the built-in photometric law
//   ends (two implementations of one law; grey levels are rounded differently);
// - its images are zero-copy, read-only numpy views of the shared memory, the same bytes
//   every cycle, the desired images sent once (tests/bench/zero_copy_law.py checks that
//   inside the process);
// - the observation of a dots scenario is what it has: points, no pliers fields; the true
//   points only with depth dense;
// - nothing is left in /dev/shm.

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/bench/cli.h"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using servobench_test::Result;
using servobench_test::Servobench;

json Read(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

// the shared-memory objects this machine holds now
int SharedMemoryObjects() {
  int n = 0;
  for (const auto& e : fs::directory_iterator("/dev/shm")) n += e.path().filename().string().rfind("servobench-", 0) == 0;
  return n;
}

const std::string kSource = SERVOBENCH_SOURCE_DIR;

TEST(ExternalImagesTest, APythonLawOnImagesRunsInASweepBesideTheBuiltInImageLaws) {
  const fs::path dir = servobench_test::ScratchDir("external_images_sweep");
  const int shm_before = SharedMemoryObjects();
  const std::string python = "/usr/bin/python3 " + kSource + "/examples/python_controller/photometric.py";
  std::ofstream(dir / "spec.json") << R"({"format": 1, "name": "images", "scenario": "poster",
    "controllers": [{"name": "photometric", "gains": [0.1]},
                    {"name": "external", "gains": [0.1], "protocol": 2, "images": true, "depth": "scalar",
                     "command": ")" + python + R"("},
                    {"name": "feature_ibvs", "gains": [0.1], "detector": ["orb", "sift"]}],
    "start": {"poses": [{"t_m": [0.01, -0.01, 0.51], "thetau_deg": [1, -1, 3]}]},
    "episode": {"timeout_s": 30, "converged_cycles": 300}})";
  const Result r = Servobench("sweep " + (dir / "spec.json").string() + " --quiet -j 2 --allow-commands --out " +
                              (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json s = Read(dir / "out" / "summary.json");
  ASSERT_EQ(s["episodes"].size(), 4u);
  json builtin, python_law;
  for (const json& e : s["episodes"]) {
    EXPECT_TRUE(e["converged"].get<bool>()) << e["group"];
    EXPECT_EQ(e["metrics"]["pose_success_strict"], 1) << e["group"];
    const std::string group = e["group"];
    if (group.rfind("photometric", 0) == 0) builtin = e["metrics"];
    if (group.rfind("external", 0) == 0) python_law = e["metrics"];
  }
  ASSERT_FALSE(builtin.is_null());
  ASSERT_FALSE(python_law.is_null());
  EXPECT_EQ(builtin["cycles_to_converge"], python_law["cycles_to_converge"]);
  EXPECT_NEAR(builtin["final_position_error_mm"].get<double>(), python_law["final_position_error_mm"].get<double>(), 0.01);
  EXPECT_NEAR(builtin["final_rotation_error_deg"].get<double>(), python_law["final_rotation_error_deg"].get<double>(),
              0.001);
  // an external law's L is not the harness's to know: no rank, no condition
  EXPECT_FALSE(python_law.contains("max_condition"));
  EXPECT_FALSE(python_law.contains("min_rank"));
  EXPECT_EQ(SharedMemoryObjects(), shm_before);
}

TEST(ExternalImagesTest, ImagesAreZeroCopyViewsOfTheSharedMemory) {
  const fs::path dir = servobench_test::ScratchDir("external_images_zero_copy");
  const int shm_before = SharedMemoryObjects();
  const std::string law = "/usr/bin/python3 " + kSource + "/tests/bench/zero_copy_law.py";
  for (const std::string camera : {"mono", "stereo"}) {
    const Result r = Servobench("run --scenario poster --camera " + camera + " --controller external --command '" + law +
                                "' --param controller.protocol=2 --param controller.images=true"
                                " --param episode.max_cycles_per_phase=20 --out " + (dir / (camera + ".json")).string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json m = Read(dir / (camera + ".json"))["metrics"];
    EXPECT_EQ(m["reason"], "timeout") << camera << ": " << m["reason_detail"];   // 20 cycles, no controller_error
  }
  EXPECT_EQ(SharedMemoryObjects(), shm_before);
}

// what a process is sent: the first observation line, captured by a shell law that
// keeps it and answers a zero twist
json FirstObservation(const fs::path& dir, const std::string& args) {
  std::ofstream(dir / "law.sh") << "read hello\n"
                                   "echo '{\"protocol\": \"servobench.controller/2\"}'\n"
                                   "read first\n"
                                   "printf '%s\\n' \"$first\" > " + (dir / "first.json").string() + "\n"
                                   "echo '{\"twist_E\": [0, 0, 0, 0, 0, 0]}'\n"
                                   "while read line; do echo '{\"twist_E\": [0, 0, 0, 0, 0, 0]}'; done\n";
  const Result r = Servobench("run --controller external --command 'sh " + (dir / "law.sh").string() +
                              "' --param controller.protocol=2 --param episode.max_cycles_per_phase=3 " + args +
                              " --out " + (dir / "run.json").string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return Read(dir / "first.json");
}

TEST(ExternalImagesTest, TheObservationIsWhatTheScenarioHas) {
  const fs::path dir = servobench_test::ScratchDir("external_images_observation");
  const json dots = FirstObservation(dir, "--scenario free_camera --param episode.perception=ideal");
  EXPECT_EQ(dots["cameras"], 1);
  EXPECT_EQ(dots["points"].size(), 1u);
  EXPECT_EQ(dots["points"][0].size(), 4u);       // the four dots, (u, v) each
  EXPECT_EQ(dots["calibration"].size(), 1u);     // one camera, not a mono rig twice
  EXPECT_FALSE(dots.contains("blobs"));          // no pliers fields
  EXPECT_FALSE(dots.contains("true_points_E"));  // privileged: only with depth dense
  EXPECT_FALSE(dots.contains("frames"));         // no images declared
  EXPECT_FALSE(dots.contains("depth_prior_m"));

  const json scalar = FirstObservation(dir, "--scenario free_camera --param controller.depth=scalar --param "
                                            "episode.perception=ideal");
  EXPECT_DOUBLE_EQ(scalar["depth_prior_m"].get<double>(), 0.5);   // the goal's distance

  const json dense = FirstObservation(dir, "--scenario poster --param controller.depth=dense");
  EXPECT_EQ(dense["true_points_E"].size(), 4u);
  EXPECT_EQ(dense["frames"]["depth_m"].size(), 1u);
  EXPECT_EQ(dense["shm"]["bytes"], 2 * 320 * 240 * 4);   // the current and the desired depth map

  const json pliers = FirstObservation(dir, "--scenario pliers --param episode.perception=ideal");
  EXPECT_EQ(pliers["blobs"].size(), 2u);   // the pliers' oriented blobs, where there are such
  EXPECT_EQ(pliers["points"].size(), 2u);  // two cameras
}

}  // namespace
