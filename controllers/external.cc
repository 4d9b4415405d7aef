#include "controllers/external.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>

#include "config/json_archive.h"
#include "controllers/blob2d.h"

namespace servobench {
namespace {

constexpr const char* kProtocol = "servobench.controller/1";

nlohmann::json Vector(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

nlohmann::json Stereo(const StereoBlobObservation& o) {
  nlohmann::json blobs = nlohmann::json::array();
  for (const StereoBlob& b : o.blobs) {
    nlohmann::json image = nlohmann::json::array();
    for (int c = 0; c < 2; ++c) image.push_back({b.image[c].u, b.image[c].v, b.image[c].theta});
    blobs.push_back({{"image", image}, {"p_E", Vector(b.p_E)}, {"d_E", Vector(b.d_E)},
                     {"n_C", {Vector(b.n_C[0]), Vector(b.n_C[1])}}});
  }
  return blobs;
}

// per camera of the believed calibration: intrinsics and X_EC (rotation by rows)
nlohmann::json CalibrationJson(const StereoCalibration& calibration) {
  nlohmann::json cameras = nlohmann::json::array();
  for (int c = 0; c < 2; ++c) {
    const CameraCalibration& cam = calibration.camera[c];
    const Eigen::Matrix3d R = cam.X_EC.linear();
    cameras.push_back({{"fu", cam.intrinsics.fu}, {"fv", cam.intrinsics.fv}, {"u0", cam.intrinsics.u0},
                       {"v0", cam.intrinsics.v0}, {"width", cam.intrinsics.width}, {"height", cam.intrinsics.height},
                       {"X_EC", {{"rotation", {Vector(R.row(0)), Vector(R.row(1)), Vector(R.row(2))}},
                                 {"translation", Vector(cam.X_EC.translation())}}}});
  }
  return cameras;
}


bool SameCalibration(const StereoCalibration& a, const StereoCalibration& b) {
  for (int c = 0; c < 2; ++c) {
    const PinholeIntrinsics &ka = a.camera[c].intrinsics, &kb = b.camera[c].intrinsics;
    if (ka.fu != kb.fu || ka.fv != kb.fv || ka.u0 != kb.u0 || ka.v0 != kb.v0 || ka.width != kb.width ||
        ka.height != kb.height || a.camera[c].X_EC.matrix() != b.camera[c].X_EC.matrix()) {
      return false;
    }
  }
  return true;
}

}  // namespace

void ExternalController::Params::Validate() const {
  TwistLawParams::Validate();
  Require(timeout_s > 0 && timeout_s <= 60, "timeout_s " + std::to_string(timeout_s) + " is out of range (0, 60]");
}

ExternalController::ExternalController(const Params& params, double control_period_s)
    : Controller(params, control_period_s), params_(params) {
  params.Validate();
  // not in Validate: a spec validates each swept field on its own, command or not
  Require(!params.command.empty(), "external: no command (the program that computes the twist)");
  int in[2], out[2], err[2];
  if (pipe2(in, O_CLOEXEC) != 0 || pipe2(out, O_CLOEXEC) != 0 || pipe2(err, O_CLOEXEC) != 0) {
    throw ControllerProcessError("external: pipe failed");
  }
  pid_ = fork();
  if (pid_ < 0) throw ControllerProcessError("external: fork failed");
  if (pid_ == 0) {
    dup2(in[0], 0);
    dup2(out[1], 1);
    dup2(err[1], 2);
    execl("/bin/sh", "sh", "-c", params.command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  close(in[0]);
  close(out[1]);
  close(err[1]);
  to_ = in[1];
  from_ = out[0];
  errors_ = err[0];
  fcntl(errors_, F_SETFL, O_NONBLOCK);
  signal(SIGPIPE, SIG_IGN);   // a process that died is noticed as such, not as a signal
  const nlohmann::json params_json = ToJson(params_);
  const nlohmann::json hello = {{"protocol", kProtocol}, {"params", params_json}, {"period_s", control_period_s}};
  const nlohmann::json reply = Exchange(hello.dump() + "\n", "handshake");
  if (!reply.is_object() || reply.value("protocol", "") != kProtocol) {
    Fail("the handshake answered " + reply.dump().substr(0, 80) + ", not {\"protocol\": \"" + kProtocol + "\"}");
  }
}

ExternalController::~ExternalController() {
  if (to_ >= 0) close(to_);   // EOF: a well-behaved process exits
  if (pid_ > 0) {
    for (int i = 0; i < 50 && waitpid(pid_, nullptr, WNOHANG) == 0; ++i) usleep(2000);
    if (kill(pid_, 0) == 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  if (from_ >= 0) close(from_);
  if (errors_ >= 0) close(errors_);
}

void ExternalController::Fail(const std::string& why) const {
  // the process's last line on stderr says what it thought went wrong
  std::string text, last;
  char buf[4096];
  ssize_t n;
  while ((n = read(errors_, buf, sizeof(buf))) > 0) text.append(buf, n);
  for (size_t end = text.size(); end > 0;) {
    const size_t start = text.rfind('\n', end - 1);
    const std::string line = text.substr(start == std::string::npos ? 0 : start + 1,
                                         end - (start == std::string::npos ? 0 : start + 1));
    if (!line.empty()) {
      last = line;
      break;
    }
    if (start == std::string::npos) break;
    end = start;
  }
  throw ControllerProcessError("external '" + params_.command + "': " + why +
                               (last.empty() ? "" : " (its stderr: " + last + ")"));
}

nlohmann::json ExternalController::Exchange(const std::string& line, const char* what) const {
  for (size_t done = 0; done < line.size();) {
    const ssize_t n = write(to_, line.data() + done, line.size() - done);
    if (n <= 0) Fail(std::string("the process is gone (") + what + " not delivered)");
    done += static_cast<size_t>(n);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(params_.timeout_s);
  size_t eol;
  while ((eol = buffer_.find('\n')) == std::string::npos) {
    const double left = std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) Fail(std::string("no ") + what + " reply within " + std::to_string(params_.timeout_s) + " s");
    pollfd p{from_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(std::ceil(left * 1000))) <= 0) continue;
    char buf[65536];
    const ssize_t n = read(from_, buf, sizeof(buf));
    if (n <= 0) {
      int status = 0;
      waitpid(pid_, &status, 0);
      const_cast<ExternalController*>(this)->pid_ = -1;
      Fail(WIFEXITED(status) ? "the process exited with status " + std::to_string(WEXITSTATUS(status))
                             : "the process was killed by signal " + std::to_string(WTERMSIG(status)));
    }
    buffer_.append(buf, n);
  }
  const std::string reply = buffer_.substr(0, eol);
  buffer_.erase(0, eol + 1);
  try {
    return nlohmann::json::parse(reply);
  } catch (const std::exception&) {
    Fail(std::string("its ") + what + " reply is not JSON: " + reply.substr(0, 80));
  }
}

Eigen::VectorXd ExternalController::Features(const StereoBlobObservation& o) const { return StackImageFeatures(o); }

Eigen::MatrixXd ExternalController::InteractionMatrix(const StereoBlobObservation&, const StereoCalibration&) const {
  return Eigen::MatrixXd(0, 6);
}

Eigen::VectorXd ExternalController::Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const {
  return ImageFeatureError(s, s_star);
}

ControlStep ExternalController::Compute(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                                        const StereoCalibration& calibration) const {
  ControlStep step;
  step.features = Features(current);
  step.error = Error(step.features, Features(desired));
  step.interaction = Eigen::MatrixXd(0, 6);
  step.rank = 6;   // not the harness's to know
  // the line ObservationJson makes, with the calibration's text kept while it stays the
  // same (it is most of the line, and the same every cycle of an episode)
  if (calibration_text_.empty() || !SameCalibration(calibration, calibration_)) {
    calibration_ = calibration;
    calibration_text_ = CalibrationJson(calibration).dump();
  }
  const std::string line = "{\"blobs\":" + Stereo(current).dump() + ",\"calibration\":" + calibration_text_ +
                           ",\"cycle\":" + std::to_string(cycle_++) + ",\"desired\":" + Stereo(desired).dump() +
                           ",\"period_s\":" + nlohmann::json(control_period_s()).dump() + "}\n";
  const nlohmann::json reply = Exchange(line, "cycle");
  if (!reply.is_object() || !reply.contains("twist_E") || !reply["twist_E"].is_array() ||
      reply["twist_E"].size() != 6) {
    Fail("its reply is not {\"twist_E\": [6 numbers]}: " + reply.dump().substr(0, 80));
  }
  for (int i = 0; i < 6; ++i) {
    if (!reply["twist_E"][i].is_number()) Fail("twist_E[" + std::to_string(i) + "] is not a number");
    step.twist_E[i] = reply["twist_E"][i].get<double>();
  }
  if (!step.twist_E.allFinite()) Fail("its twist is not finite");
  return step;
}

}  // namespace servobench
