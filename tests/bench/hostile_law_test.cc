// What a law, a record or a full disk must not do to the harness (issue 33), end to end
// through the executable: a protocol-2 law that shrinks the shared memory it was given
// (before: SIGBUS, `run` exit 135 and no record), a daemon that leaves the process group
// and drops its environment (before: it outlived the episode), a harness killed mid-episode
// (its law must go with it), and `--video` onto a full disk (before: exit 0 and a truncated
// AVI).

#include <signal.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>

#include "tests/bench/cli.h"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using servobench_test::Result;
using servobench_test::Servobench;

fs::path Scratch(const std::string& name) { return servobench_test::ScratchDir("hostile_" + name); }

json Read(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

int Lines(const std::string& text) { return static_cast<int>(std::count(text.begin(), text.end(), '\n')); }

// processes whose command line holds marker ("sleep 301[.]25": the pattern's own shell does
// not match it), zombies not counted (a dead process its parent has not reaped yet)
int Living(const std::string& marker) {
  const size_t dot = marker.find('.');
  const std::string pattern = marker.substr(0, dot) + "[.]" + marker.substr(dot + 1);
  FILE* p = popen(("pgrep -f '" + pattern + "' | while read p; do grep -q '^State:.*Z' /proc/$p/status 2>/dev/null"
                   " || echo $p; done | wc -l").c_str(), "r");
  int n = 0;
  if (p) {
    if (std::fscanf(p, "%d", &n) != 1) n = 0;
    pclose(p);
  }
  return n;
}

void KillMarked(const std::string& marker) {
  const size_t dot = marker.find('.');
  std::system(("pkill -9 -f '" + marker.substr(0, dot) + "[.]" + marker.substr(dot + 1) + "'").c_str());
}

std::string Source(const std::string& path) { return std::string(SERVOBENCH_SOURCE_DIR) + "/" + path; }

// A law that starts a daemon the way one escapes a process group and its token: a subshell
// forks `setsid env -i sleep MARK` and exits (a double fork; the daemon has no environment),
// then the law runs the numpy blob2d, which converges.
fs::path DaemonLaw(const fs::path& dir, const std::string& marker) {
  const fs::path law = dir / "envi_daemon.sh";
  std::ofstream(law) << "#!/bin/sh\n( setsid env -i /bin/sleep " << marker
                     << " </dev/null >/dev/null 2>&1 & )\nexec /usr/bin/python3 " << Source("examples/python_controller/blob2d.py")
                     << "\n";
  return law;
}

const std::string kPliers = "run --scenario pliers --controller external --gain 0.2 --perception ideal "
                            "--start-rotation 20 --timeout 20 --allow-commands ";

// A daemon that leaves the group and drops its environment: gone when the episode ends, in
// every containment the kernel gives (the record names the one that ran); before, it lived on.
TEST(HostileLawTest, ADaemonThatLeavesTheGroupAndDropsItsEnvironmentDiesWithTheEpisode) {
  const fs::path dir = Scratch("daemon");
  for (const std::string containment : {"", "pid_namespace", "user_pid_namespace"}) {
    const std::string marker = "302.1" + std::to_string(getpid() % 1000);
    const Result r = Servobench(kPliers + "--command '/bin/sh " + DaemonLaw(dir, marker).string() + "' --out " +
                                    (dir / "r.json").string(),
                                containment.empty() ? "" : "SERVOBENCH_CONTAINMENT=" + containment);
    if (containment == "user_pid_namespace" && r.exit_code == 0 &&
        Read(dir / "r.json")["metrics"]["reason"] == "controller_error") {
      GTEST_SKIP() << "no user namespaces here: " << Read(dir / "r.json")["metrics"]["reason_detail"];
    }
    ASSERT_EQ(r.exit_code, 0) << containment << ": " << r.err;
    const json record = Read(dir / "r.json");
    EXPECT_EQ(record["metrics"]["reason"], "converged") << containment << ": " << record["metrics"].dump();
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    EXPECT_EQ(Living(marker), 0) << containment << ": the daemon outlived its episode";
    KillMarked(marker);
    const std::string ran = record["metadata"].value("law_process", json::object()).value("containment", "none");
    EXPECT_EQ(ran, containment.empty() ? (geteuid() == 0 ? "pid_namespace" : "user_pid_namespace") : containment);
  }
}

// The same as an unprivileged user (nobody): the kernel's containment is a user namespace
TEST(HostileLawTest, AnUnprivilegedHarnessHoldsItsLawsInAUserNamespace) {
  if (geteuid() != 0 || std::system("command -v setpriv >/dev/null") != 0) GTEST_SKIP() << "needs root and setpriv";
  const fs::path dir = Scratch("nobody");
  fs::permissions(dir, fs::perms::all);
  const std::string marker = "302.2" + std::to_string(getpid() % 1000);
  const fs::path law = DaemonLaw(dir, marker);
  fs::permissions(law, fs::perms::all);
  const Result r = Servobench(kPliers + "--command '/bin/sh " + law.string() + "' --out " + (dir / "r.json").string(),
                              "setpriv --reuid=65534 --regid=65534 --clear-groups");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json record = Read(dir / "r.json");
  const std::string ran = record["metadata"].value("law_process", json::object()).value("containment", "none");
  if (ran == "process_group") {
    KillMarked(marker);
    GTEST_SKIP() << "this kernel gives no user namespace to nobody";
  }
  EXPECT_EQ(ran, "user_pid_namespace");
  EXPECT_EQ(record["metrics"]["reason"], "converged") << record["metrics"].dump();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(Living(marker), 0) << "the daemon outlived its episode";
  KillMarked(marker);
}

// A harness killed mid-episode (kill -9: no destructor runs) takes its law and what the law
// started with it: the namespace's init dies with its parent (PR_SET_PDEATHSIG)
TEST(HostileLawTest, AKilledHarnessTakesItsLawWithIt) {
  const fs::path dir = Scratch("killed");
  const std::string marker = "302.3" + std::to_string(getpid() % 1000);
  const fs::path law = dir / "stuck.sh";
  std::ofstream(law) << "#!/bin/sh\nread hello\necho '{\"protocol\": \"servobench.controller/1\"}'\n"
                     << "( setsid env -i /bin/sleep " << marker << " </dev/null >/dev/null 2>&1 & )\n"
                     << "exec /bin/sleep " << marker << "\n";
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string out = (dir / "r.json").string(), command = "/bin/sh " + law.string();
    const std::string exe = servobench_test::Executable();
    execl(exe.c_str(), "servobench", "run", "--scenario", "pliers", "--controller", "external",
          "--perception", "ideal", "--allow-commands", "--command", command.c_str(), "--param",
          "controller.timeout_s=60", "--out", out.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  for (int i = 0; i < 100 && Living(marker) < 2; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_EQ(Living(marker), 2) << "the law and its daemon did not start";
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  for (int i = 0; i < 40 && Living(marker) > 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(Living(marker), 0) << "the law outlived its killed harness";
  KillMarked(marker);
}

// A protocol-2 law that shrinks (and grows) the shared memory of its images: the harness
// goes on, and the episode ends controller_error with the law's reason. The memory is
// sealed (the law is refused: "Operation not permitted"), or, where it is not, a copy the
// harness never maps (the law shrinks it, and the harness's next write grows it again).
// Before: SIGBUS, exit 135, no record.
TEST(HostileLawTest, ALawThatShrinksItsSharedMemoryCannotCrashTheHarness) {
  const fs::path dir = Scratch("shm");
  for (const std::string frames : {"sealed", "copied"}) {
    const std::string marker = "302.4" + std::to_string(getpid() % 1000);
    const Result r = Servobench("run --scenario free_camera --controller external --param controller.protocol=2 "
                                "--param controller.images=true --allow-commands --command '/usr/bin/python3 " +
                                    Source("tests/soak/shm_truncating.py") + " " + marker + " " + frames + "' --out " +
                                    (dir / "r.json").string(),
                                "SERVOBENCH_SHARED_FRAMES=" + frames);
    ASSERT_EQ(r.exit_code, 0) << frames << ": " << r.err;
    const json m = Read(dir / "r.json")["metrics"];
    EXPECT_EQ(m["reason"], "controller_error") << frames;
    const std::string detail = m["reason_detail"];
    EXPECT_NE(detail.find("exited with status 8"), std::string::npos) << frames << ": " << detail;
    EXPECT_NE(detail.find(frames == "sealed" ? "shm: refused" : "shm: shrank"), std::string::npos)
        << frames << ": " << detail;
    EXPECT_EQ(Living(marker), 0) << frames;
    KillMarked(marker);
  }
}

// --video writes a whole AVI, frame by frame, that OpenCV reads back; onto a full disk it is
// exit 3 in one line naming why, and neither the video nor the record is left (before: exit
// 0 and a truncated AVI)
TEST(HostileLawTest, AVideoIsWholeOrNotThere) {
  const fs::path dir = Scratch("video");
  const std::string episode = "run --scenario pliers --controller blob2d --gain 0.2 --start-rotation 10 --timeout 1 ";
  const Result ok = Servobench(episode + "--out " + (dir / "r.json").string() + " --video " + (dir / "v.avi").string());
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  cv::VideoCapture video((dir / "v.avi").string(), cv::CAP_OPENCV_MJPEG);
  ASSERT_TRUE(video.isOpened());
  int frames = 0;
  cv::Mat frame, first;
  while (video.read(frame)) {
    if (frames++ == 0) first = frame.clone();
  }
  EXPECT_EQ(frames, static_cast<int>(Read(dir / "r.json")["trace"].size()));
  EXPECT_EQ(first.cols, 2 * 320);
  EXPECT_EQ(first.rows, 240);
  EXPECT_NEAR(video.get(cv::CAP_PROP_FPS), 30, 1e-6);

  const fs::path small = dir / "small";
  fs::create_directories(small);
  if (geteuid() != 0 || mount("tmpfs", small.c_str(), "tmpfs", 0, "size=64k") != 0) {
    GTEST_SKIP() << "needs root to mount a 64 KiB tmpfs";
  }
  const Result full = Servobench(episode + "--out " + (dir / "r2.json").string() + " --video " +
                                 (small / "v.avi").string());
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(small)) left.push_back(e.path().filename().string());
  umount(small.c_str());
  EXPECT_EQ(full.exit_code, 3) << full.err;
  EXPECT_NE(full.err.find("No space left on device"), std::string::npos) << full.err;
  EXPECT_EQ(Lines(full.err), 1) << full.err;
  EXPECT_TRUE(left.empty()) << left.front();
  EXPECT_FALSE(fs::exists(dir / "r2.json"));
}

}  // namespace
