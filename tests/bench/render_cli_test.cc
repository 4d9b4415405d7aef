// `servobench render` end to end, as a user runs it: the files it writes, and the one-line
// errors and exit codes (2 usage, 3 environment) with nothing left behind.

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

namespace {
namespace fs = std::filesystem;

struct Result {
  int exit_code;
  std::string stderr_text;
};

Result RunServobench(const std::string& args, const std::string& env = "") {
  // one file per test: ctest runs tests in parallel
  const std::string err = ::testing::TempDir() + "/stderr_" +
                          ::testing::UnitTest::GetInstance()->current_test_info()->name() +
                          ".txt";
  const std::string command =
      env + " " + SERVOBENCH_EXECUTABLE + " " + args + " 2>" + err + " >/dev/null";
  const int status = std::system(command.c_str());
  std::ifstream in(err);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text};
}

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / name;
  fs::remove_all(dir);
  return dir;
}

int LineCount(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

TEST(RenderCliTest, WritesBothViewsDepthAndCameraParameters) {
  const fs::path out = FreshDir("render_ok");
  const Result r = RunServobench("render --scene pliers --rig eye_in_hand --width 160 --height 120 "
                       "--depth --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  for (const char* f : {"left.png", "right.png", "left_depth.png", "right_depth.png"}) {
    const cv::Mat image = cv::imread((out / f).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(image.empty()) << f;
    EXPECT_EQ(image.cols, 160);
    EXPECT_EQ(image.rows, 120);
  }
  EXPECT_EQ(cv::imread((out / "left_depth.png").string(), cv::IMREAD_UNCHANGED).depth(), CV_16U);
  std::ifstream in(out / "cameras.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["cameras"]["left"]["intrinsics"]["width"], 160);
  EXPECT_EQ(j["cameras"]["left"]["X_WC"]["rotation"].size(), 3u);
  EXPECT_FALSE(j["renderer"]["gl_renderer"].get<std::string>().empty());
  // the two cameras are a baseline apart
  const auto& tl = j["cameras"]["left"]["X_WC"]["translation"];
  const auto& tr = j["cameras"]["right"]["X_WC"]["translation"];
  double b2 = 0;
  for (int i = 0; i < 3; ++i) b2 += std::pow(tl[i].get<double>() - tr[i].get<double>(), 2);
  EXPECT_NEAR(std::sqrt(b2), 0.10, 1e-9);
}

TEST(RenderCliTest, UnknownSceneOrRigIsAUsageError) {
  const fs::path out = FreshDir("render_bad_scene");
  Result r = RunServobench("render --scene kitchen --rig head --out " + out.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.stderr_text.find("unknown scene 'kitchen'"), std::string::npos) << r.stderr_text;
  EXPECT_EQ(LineCount(r.stderr_text), 1) << r.stderr_text;
  EXPECT_FALSE(fs::exists(out));

  r = RunServobench("render --scene pliers --rig head --out " + out.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.stderr_text.find("no rig 'head'"), std::string::npos) << r.stderr_text;
  EXPECT_FALSE(fs::exists(out));

  r = RunServobench("render --scene pliers --rig eye_in_hand --width -3 --out " + out.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(out));
}

TEST(RenderCliTest, UnreadableModelIsAnEnvironmentError) {
  const fs::path out = FreshDir("render_no_model");
  const Result r = RunServobench("render --scene pliers --rig eye_in_hand --out " + out.string(),
                       "SERVOBENCH_MODELS=/nonexistent");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.stderr_text.find("/nonexistent/scenes/pliers/scene.xml"), std::string::npos)
      << r.stderr_text;
  EXPECT_EQ(LineCount(r.stderr_text), 1) << r.stderr_text;
  EXPECT_FALSE(fs::exists(out));
}

TEST(RenderCliTest, NoEglIsAnEnvironmentError) {
  const fs::path out = FreshDir("render_no_egl");
  // GLVND finds no EGL vendor library: no platform can be initialised
  const Result r = RunServobench("render --scene pliers --rig eye_in_hand --out " + out.string(),
                       "__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json "
                       "__EGL_VENDOR_LIBRARY_DIRS=/nonexistent");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.stderr_text.find("EGL"), std::string::npos) << r.stderr_text;
  EXPECT_EQ(LineCount(r.stderr_text), 1) << r.stderr_text;
  EXPECT_FALSE(fs::exists(out));
}

TEST(RenderCliTest, UnwritableOutputIsAnEnvironmentError) {
  const fs::path blocker = FreshDir("render_blocker");
  std::ofstream(blocker.string()) << "a file, not a folder";
  const Result r = RunServobench("render --scene pliers --rig eye_in_hand --out " + (blocker / "x").string());
  EXPECT_EQ(r.exit_code, 3) << r.stderr_text;
  EXPECT_EQ(LineCount(r.stderr_text), 1) << r.stderr_text;
  fs::remove(blocker);
}

}  // namespace
