#include "controllers/external.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include <Eigen/SVD>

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

nlohmann::json Rows(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < m.rows(); ++i) rows.push_back(Vector(m.row(i)));
  return rows;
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
    cameras.push_back({{"fu", cam.intrinsics.fu}, {"fv", cam.intrinsics.fv}, {"u0", cam.intrinsics.u0},
                       {"v0", cam.intrinsics.v0}, {"width", cam.intrinsics.width}, {"height", cam.intrinsics.height},
                       {"X_EC", {{"rotation", Rows(cam.X_EC.linear())}, {"translation", Vector(cam.X_EC.translation())}}}});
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

void ExternalCommand::Validate() const {
  Require(timeout_s > 0 && timeout_s <= 60, "timeout_s " + std::to_string(timeout_s) + " is out of range (0, 60]");
}

ExternalProcess::ExternalProcess(const ExternalCommand& command, const char* law, const nlohmann::json& params,
                                 double period_s)
    : command_(command) {
  // not in Validate: a spec validates each swept field on its own, command or not
  Require(!command.command.empty(), "external: no command (the program that computes the law)");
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
    execl("/bin/sh", "sh", "-c", command.command.c_str(), static_cast<char*>(nullptr));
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
  const nlohmann::json hello = {{"protocol", kProtocol}, {"law", law}, {"params", params}, {"period_s", period_s}};
  const nlohmann::json reply = Exchange(hello.dump() + "\n", "handshake");
  if (!reply.is_object() || reply.value("protocol", "") != kProtocol) {
    Fail("the handshake answered " + reply.dump().substr(0, 80) + ", not {\"protocol\": \"" + kProtocol + "\"}");
  }
}

ExternalProcess::~ExternalProcess() {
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

void ExternalProcess::Fail(const std::string& why) {
  // the process's last line on stderr says what it thought went wrong
  std::string text, last;
  char buf[4096];
  ssize_t n;
  while ((n = read(errors_, buf, sizeof(buf))) > 0) text.append(buf, n);
  size_t end = text.size();
  while (last.empty() && end > 0) {
    const size_t newline = text.rfind('\n', end - 1);
    const size_t start = newline == std::string::npos ? 0 : newline + 1;
    last = text.substr(start, end - start);
    if (newline == std::string::npos) break;
    end = newline;
  }
  throw ControllerProcessError("external '" + command_.command + "': " + why +
                               (last.empty() ? "" : " (its stderr: " + last + ")"));
}

nlohmann::json ExternalProcess::Exchange(const std::string& line, const char* what) {
  for (size_t done = 0; done < line.size();) {
    const ssize_t n = write(to_, line.data() + done, line.size() - done);
    if (n <= 0) Fail(std::string("the process is gone (") + what + " not delivered)");
    done += static_cast<size_t>(n);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(command_.timeout_s);
  size_t eol;
  while ((eol = buffer_.find('\n')) == std::string::npos) {
    const double left = std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) Fail(std::string("no ") + what + " reply within " + std::to_string(command_.timeout_s) + " s");
    pollfd p{from_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(std::ceil(left * 1000))) <= 0) continue;
    char buf[65536];
    const ssize_t n = read(from_, buf, sizeof(buf));
    if (n <= 0) {
      int status = 0;
      waitpid(pid_, &status, 0);
      pid_ = -1;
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

Eigen::VectorXd ExternalProcess::Numbers(const nlohmann::json& reply, const char* name, int n) {
  if (!reply.is_object() || !reply.contains(name) || !reply[name].is_array() || static_cast<int>(reply[name].size()) != n) {
    Fail("its reply is not {\"" + std::string(name) + "\": [" + std::to_string(n) + " numbers]}: " +
         reply.dump().substr(0, 80));
  }
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) {
    if (!reply[name][i].is_number()) Fail(std::string(name) + "[" + std::to_string(i) + "] is not a number");
    v[i] = reply[name][i].get<double>();
  }
  if (!v.allFinite()) Fail(std::string("its ") + name + " is not finite");
  return v;
}

// --- twist laws ---------------------------------------------------------------------

ExternalController::ExternalController(const Params& params, double control_period_s)
    : Controller(params, control_period_s) {
  params.Validate();
  process_ = std::make_unique<ExternalProcess>(params, "twist", ToJson(params), control_period_s);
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
  // the calibration's text is kept while it stays the same: most of the line, and the
  // same every cycle of an episode
  if (calibration_text_.empty() || !SameCalibration(calibration, calibration_)) {
    calibration_ = calibration;
    calibration_text_ = CalibrationJson(calibration).dump();
  }
  const std::string line = "{\"blobs\":" + Stereo(current).dump() + ",\"calibration\":" + calibration_text_ +
                           ",\"cycle\":" + std::to_string(cycle_++) + ",\"desired\":" + Stereo(desired).dump() +
                           ",\"period_s\":" + nlohmann::json(control_period_s()).dump() + "}\n";
  step.twist_E = process_->Numbers(process_->Exchange(line, "cycle"), "twist_E", 6);
  return step;
}

// --- TCP-increment laws -------------------------------------------------------------

ExternalTcpLaw::ExternalTcpLaw(const Params& params) : TcpServoLaw(params) {
  params.Validate();
  process_ = std::make_unique<ExternalProcess>(params, "tcp_increment", ToJson(params), 0.0);
}

TcpServoStep ExternalTcpLaw::Step(const Eigen::VectorXd& Q, const Eigen::VectorXd& Q_star, const Eigen::VectorXd& Sv,
                                  const Eigen::MatrixXd& J_model, const std::vector<bool>& rotational) {
  nlohmann::json flags = nlohmann::json::array();
  for (size_t i = 0; i < static_cast<size_t>(Sv.size()); ++i) flags.push_back(i < rotational.size() && rotational[i]);
  const nlohmann::json observation = {{"Q", Vector(Q)},        {"Q_star", Vector(Q_star)}, {"Sv", Vector(Sv)},
                                      {"J_model", Rows(J_model)}, {"rotational", flags},    {"cycle", cycle_++}};
  const nlohmann::json reply = process_->Exchange(observation.dump() + "\n", "cycle");
  TcpServoStep step;
  step.C = process_->Numbers(reply, "C", static_cast<int>(Sv.size()));
  if (!reply.contains("done") || !reply["done"].is_boolean()) process_->Fail("its reply has no \"done\": true|false");
  step.within_eta = reply["done"].get<bool>();
  step.error = Q_star - Q;
  step.J = J_model;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J_model);
  const Eigen::VectorXd& sigma = svd.singularValues();
  step.condition = sigma[sigma.size() - 1] > 0 ? sigma[0] / sigma[sigma.size() - 1] : INFINITY;
  for (int i = 0; i < sigma.size(); ++i) step.rank += sigma[i] > 1e-12 * sigma[0];
  for (int i = 0; i < step.C.size(); ++i) {   // the same limits as every TCP law's
    const double limit = i < static_cast<int>(rotational.size()) && rotational[i] ? config().max_step_rad
                                                                                     : config().max_step_m;
    step.C[i] = std::max(-limit, std::min(limit, step.C[i]));
  }
  return step;
}

}  // namespace servobench
