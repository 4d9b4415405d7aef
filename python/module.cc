// _servobench: the C++ side of `import servobench` (python/servobench/__init__.py is the
// rest): the registries' descriptions, one episode run as `servobench run` runs it (its
// record the same JSON), a sweep as `servobench sweep` runs it, laws that are Python
// callables in this process ("python": each cycle the loop calls them with what the
// external protocol would send, as Python objects, images as numpy views), and episodes
// stepped from Python (the environments of servobench/env.py).
//
// JSON crosses as text: the records are the CLI's, byte for byte, and json.loads turns them
// into dicts; ConfigError and UsageError (std::invalid_argument) arrive as ValueError.
//
// Everything runs on the caller's thread, which holds the renderer's EGL context (current
// on the thread that made it; a process holds one renderer). A stepped episode is the
// harness's Episode (harness/episode.h) stepped a cycle at a time: step() hands its law the
// action and steps on to the next cycle whose law is due, and the observation is read from
// the phase there, as the law would be given it.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <sys/time.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "bench/describe_command.h"
#include "bench/plugins.h"
#include "bench/run_record.h"
#include "bench/suite.h"
#include "bench/sweep.h"
#include "controllers/blob2d.h"
#include "controllers/external.h"
#include "controllers/matrix_rank.h"
#include "controllers/projection_servo.h"
#include "controllers/registry.h"
#include "harness/episode.h"
#include "harness/metrics.h"
#include "harness/renderer.h"
#include "harness/scenario.h"
#include "harness/servo_loop.h"

namespace py = pybind11;

namespace servobench {
namespace {

// the name a configuration gives the law of a stepped episode: its actions come from step()
constexpr const char* kSteppedLaw = "servobench.env.Env.step";

// the callables in-process laws name, by the name the record gives them ("module.qualname")
std::map<std::string, py::object>& BoundLaws() {
  static auto* laws = new std::map<std::string, py::object>();   // never destroyed: outlives the interpreter's teardown
  return *laws;
}

py::object BoundLaw(const std::string& name) {
  const auto bound = BoundLaws().find(name);
  if (bound == BoundLaws().end()) {
    throw ConfigError("controller.callable: no Python callable '" + name +
                      "' is bound here (servobench.run(config, law=f) and sweep(..., laws=...) bind them)");
  }
  return bound->second;
}

// a read-only numpy view of a cv::Mat that it keeps alive (cv::Mat counts references)
py::array View(const cv::Mat& mat, std::vector<py::ssize_t> shape, std::vector<py::ssize_t> strides,
               const unsigned char* first, const py::dtype& dtype) {
  auto* held = new cv::Mat(mat);
  py::capsule owner(held, [](void* p) { delete static_cast<cv::Mat*>(p); });
  py::array view(dtype, shape, strides, first - mat.data + held->data, owner);
  py::detail::array_proxy(view.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return view;
}

// each image as a read-only RGB numpy view of the loop's own BGR image, no copy: the
// channel axis runs backwards from the pixel's last byte (strides (3W, 3, −1)); the view
// holds the image, so it stays valid however long it is kept. np.ascontiguousarray makes a
// forward copy for libraries that need one.
py::list Images(const std::vector<cv::Mat>& bgr_images) {
  py::list images;
  for (const cv::Mat& bgr : bgr_images) {
    if (bgr.type() != CV_8UC3 || !bgr.isContinuous()) throw std::logic_error("python law: an image not continuous BGR");
    images.append(View(bgr, {bgr.rows, bgr.cols, 3}, {static_cast<py::ssize_t>(bgr.step[0]), 3, -1}, bgr.data + 2,
                       py::dtype::of<uint8_t>()));
  }
  return images;
}

// each depth map, H×W float32 metres, a view
py::list DepthMaps(const std::vector<cv::Mat>& maps) {
  py::list out;
  for (const cv::Mat& d : maps) {
    if (d.type() != CV_32F || !d.isContinuous()) throw std::logic_error("python law: a depth map not continuous float");
    out.append(View(d, {d.rows, d.cols}, {static_cast<py::ssize_t>(d.step[0]), py::ssize_t{4}}, d.data,
                    py::dtype::of<float>()));
  }
  return out;
}

// each camera's points (u, v), shape (cameras, points, 2)
py::array_t<double> Points(const StereoBlobObservation& o) {
  const py::ssize_t n = static_cast<py::ssize_t>(o.blobs.size());
  py::array_t<double> points({static_cast<py::ssize_t>(o.cameras), n, py::ssize_t{2}});
  for (int c = 0; c < o.cameras; ++c) {
    for (py::ssize_t i = 0; i < n; ++i) {
      points.mutable_at(c, i, 0) = o.blobs[i].image[c].u;
      points.mutable_at(c, i, 1) = o.blobs[i].image[c].v;
    }
  }
  return points;
}

py::array_t<double> Array(const Eigen::VectorXd& v) {
  py::array_t<double> a(v.size());
  for (Eigen::Index i = 0; i < v.size(); ++i) a.mutable_at(i) = v[i];
  return a;
}

py::array_t<double> Array(const Eigen::MatrixXd& m) {
  py::array_t<double> a({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) a.mutable_at(r, c) = m(r, c);
  }
  return a;
}

// the numbers of a Python answer as n finite numbers of one axis, or ControllerProcessError
// saying why not (what is not numbers raises in the conversion: the caller's py::error_already_set)
Eigen::VectorXd FiniteNumbers(const py::handle& value, int n, const std::string& what) {
  const py::array_t<double, py::array::c_style | py::array::forcecast> a(py::reinterpret_borrow<py::object>(value));
  if (a.ndim() != 1) {
    std::string shape;
    for (py::ssize_t d = 0; d < a.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(a.shape(d));
    throw ControllerProcessError(what + " has shape (" + shape + "), not (" + std::to_string(n) + ",)");
  }
  if (a.size() != n) {
    throw ControllerProcessError(what + " has " + std::to_string(a.size()) + " numbers, not " + std::to_string(n));
  }
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(a.data()[i])) throw ControllerProcessError(what + " is not finite");
    v[i] = a.data()[i];
  }
  return v;
}

// --- the per-cycle timeout of in-process laws ---------------------------------------------

// What the timeout raises in a Python law that overran (servobench.LawTimedOut, a
// TimeoutError), and its Python type (set when the module is made).
class LawTimedOut : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
py::handle& LawTimedOutType() {
  static py::handle type;
  return type;
}

// Calls an in-process law with its per-cycle timeout (timeout_s, as an external law's
// reply has one). A call that overruns is stopped where Python can stop it: on the main
// thread a SIGALRM timer (setitimer) whose Python handler raises LawTimedOut in the law, so
// that a sleep is woken and a loop broken; on another thread (or where the program has a
// SIGALRM handler of its own) a watchdog raises it asynchronously (PyThreadState_SetAsyncExc:
// a loop is broken, a call blocked inside C returns first). A call that took longer than
// timeout_s ends the episode as timeout, whether stopped or not (a law that catches
// LawTimedOut too). One per law, made and destroyed with the GIL held.
class LawClock {
 public:
  explicit LawClock(double timeout_s) : timeout_s_(timeout_s), thread_(PyThread_get_thread_ident()) {
    py::module_ signal = py::module_::import("signal");
    const bool main = thread_ == py::module_::import("threading").attr("main_thread")().attr("ident").cast<unsigned long>();
    if (main && signal.attr("getsignal")(signal.attr("SIGALRM")).is(signal.attr("SIG_DFL"))) {
      signal.attr("signal")(signal.attr("SIGALRM"), py::cpp_function([](py::object, py::object) {
                              // a timer that fired as the call returned raises nothing later
                              if (Armed()) throw LawTimedOut("the law overran its timeout_s");
                            }));
      alarm_ = true;
      return;
    }
    watchdog_ = std::thread([this] { Watch(); });
  }
  ~LawClock() {
    if (alarm_) {
      Disarm();
      py::module_ signal = py::module_::import("signal");
      signal.attr("signal")(signal.attr("SIGALRM"), signal.attr("SIG_DFL"));
    }
    if (watchdog_.joinable()) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        stop_ = true;
      }
      wake_.notify_one();
      py::gil_scoped_release release;   // the watchdog may be waiting for the GIL
      watchdog_.join();
    }
  }
  LawClock(const LawClock&) = delete;
  LawClock& operator=(const LawClock&) = delete;

  /// f(argument), GIL held; LawFailure("timeout") when it took longer than timeout_s.
  py::object Call(const py::object& f, const py::object& argument, const std::string& name, int cycle) {
    const auto start = std::chrono::steady_clock::now();
    Arm();
    py::object answer;
    try {
      answer = f(argument);
    } catch (py::error_already_set& e) {
      Disarm();
      if (Overran(start) || e.matches(LawTimedOutType())) {
        throw LawFailure("timeout", TimeoutDetail(name, cycle));
      }
      throw;
    }
    Disarm();
    if (Overran(start)) throw LawFailure("timeout", TimeoutDetail(name, cycle));
    return answer;
  }

 private:
  static std::atomic<bool>& Armed() {
    static std::atomic<bool> armed{false};
    return armed;
  }
  bool Overran(std::chrono::steady_clock::time_point start) const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > timeout_s_;
  }
  std::string TimeoutDetail(const std::string& name, int cycle) const {
    return name + " took longer than its timeout_s of " + FormatNumber(timeout_s_) + " s in cycle " +
           std::to_string(cycle);
  }
  void Arm() {
    if (alarm_) {
      Armed() = true;
      itimerval timer{};
      timer.it_value.tv_sec = static_cast<time_t>(timeout_s_);
      timer.it_value.tv_usec = static_cast<suseconds_t>((timeout_s_ - std::floor(timeout_s_)) * 1e6);
      if (timer.it_value.tv_sec == 0 && timer.it_value.tv_usec == 0) timer.it_value.tv_usec = 1;
      setitimer(ITIMER_REAL, &timer, nullptr);
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    deadline_ = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                        std::chrono::duration<double>(timeout_s_));
    armed_ = true;
    wake_.notify_one();
  }
  void Disarm() {
    if (alarm_) {
      Armed() = false;
      itimerval off{};
      setitimer(ITIMER_REAL, &off, nullptr);
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    armed_ = false;
    PyThreadState_SetAsyncExc(thread_, nullptr);   // one raised as a C call returned: never raised later
  }
  // the watchdog: at an armed call's deadline, LawTimedOut is raised in the law's thread.
  // It decides holding the GIL, which the law's thread holds from the call's return to
  // Disarm: so it raises only in a call still running.
  void Watch() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!stop_) {
      if (!armed_) {
        wake_.wait(lock);
        continue;
      }
      const auto deadline = deadline_;
      if (wake_.wait_until(lock, deadline) != std::cv_status::timeout || !armed_ || deadline_ != deadline) continue;
      lock.unlock();
      {
        py::gil_scoped_acquire gil;
        std::lock_guard<std::mutex> again(mutex_);
        if (armed_ && deadline_ == deadline && !stop_) {
          PyThreadState_SetAsyncExc(thread_, LawTimedOutType().ptr());
          armed_ = false;
        }
      }
      lock.lock();
    }
  }

  double timeout_s_;
  unsigned long thread_;   // the law's (Python's thread ident)
  bool alarm_ = false;
  std::thread watchdog_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::chrono::steady_clock::time_point deadline_;
  bool armed_ = false, stop_ = false;
};

// a Python exception as one line: its type and message
std::string OneLine(py::error_already_set& e) {
  std::string what = py::str(e.type().attr("__name__"));
  what += ": " + std::string(py::str(e.value()));
  for (char& c : what) c = c == '\n' ? ' ' : c;
  return what;
}

// One cycle's observation of a twist law, kept by value (the images by reference count),
// made into protocol 2's observation as Python objects; what an episode does not change
// (the desired points and images, the calibration) is made once.
struct TwistObservation {
  StereoBlobObservation current, desired;
  StereoCalibration calibration;
  int cycle = 0;
  double period_s = 0;
  std::string depth = "none";
};

class ObservationObjects {
 public:
  py::dict Make(const TwistObservation& o) {
    py::dict obs;
    obs["cycle"] = o.cycle;
    obs["period_s"] = o.period_s;
    obs["cameras"] = o.current.cameras;
    obs["points"] = Points(o.current);
    if (desired_points_.is_none()) desired_points_ = Points(o.desired);
    obs["desired_points"] = desired_points_;
    // made again only when it changes (a perturbation may drift it): comparing the numbers
    // is cheaper than writing its JSON every cycle
    if (calibration_.is_none() || !SameCalibration(o.calibration, calibration_numbers_)) {
      calibration_numbers_ = o.calibration;
      calibration_ = py::module_::import("json").attr("loads")(CalibrationJson(o.calibration, o.current.cameras).dump());
    }
    obs["calibration"] = calibration_;
    if (o.current.oriented_blobs) {   // the pliers' blobs and stereo estimates, as protocol 2's
      const nlohmann::json message = ObservationMessage(o.current, o.desired, 0, 0, "none");
      obs["blobs"] = py::module_::import("json").attr("loads")(message["blobs"].dump());
      obs["desired_blobs"] = py::module_::import("json").attr("loads")(message["desired_blobs"].dump());
    }
    if (o.depth == "scalar") obs["depth_prior_m"] = o.current.depth_prior_m;
    if (o.depth == "dense" && !o.current.true_p_E.empty()) {
      Eigen::MatrixXd points(o.current.true_p_E.size(), 3);
      for (size_t i = 0; i < o.current.true_p_E.size(); ++i) points.row(i) = o.current.true_p_E[i].transpose();
      obs["true_points_E"] = Array(points);   // privileged, as the depth maps
    }
    if (!o.current.images.empty()) {
      obs["images"] = Images(o.current.images);
      if (desired_images_.is_none()) desired_images_ = Images(o.desired.images);
      obs["desired_images"] = desired_images_;
    }
    if (!o.current.depth_m.empty()) obs["depth_m"] = DepthMaps(o.current.depth_m);
    return obs;
  }
  void Clear() { desired_points_ = desired_images_ = calibration_ = py::none(); }

 private:
  static bool SameCalibration(const StereoCalibration& a, const StereoCalibration& b) {
    for (int c = 0; c < 2; ++c) {
      const PinholeIntrinsics &p = a.camera[c].intrinsics, &q = b.camera[c].intrinsics;
      if (p.width != q.width || p.height != q.height || p.fu != q.fu || p.fv != q.fv || p.u0 != q.u0 ||
          p.v0 != q.v0 || a.camera[c].X_EC.matrix() != b.camera[c].X_EC.matrix()) {
        return false;
      }
    }
    return true;
  }

  py::object desired_points_ = py::none(), desired_images_ = py::none(), calibration_ = py::none();
  StereoCalibration calibration_numbers_;
};

// One cycle's observation of a TCP-increment law (the head scenarios).
struct TcpObservation {
  Eigen::VectorXd Q, Q_star, Sv;
  Eigen::MatrixXd J_model;
  std::vector<bool> rotational;
  int cycle = 0;
};

py::dict TcpObjects(const TcpObservation& o) {
  py::dict obs;
  obs["cycle"] = o.cycle;
  obs["Q"] = Array(o.Q);
  obs["Q_star"] = Array(o.Q_star);
  obs["Sv"] = Array(o.Sv);
  obs["J_model"] = Array(o.J_model);
  py::list flags;
  for (Eigen::Index i = 0; i < o.Sv.size(); ++i) flags.append(i < static_cast<Eigen::Index>(o.rotational.size()) && o.rotational[i]);
  obs["rotational"] = flags;
  return obs;
}

// --- episodes stepped from Python ------------------------------------------------------

// The environment's episode (harness/episode.h), stepped on the caller's thread: Begin
// resets it and Step steps it with an action, each running on to the next cycle whose law
// is due (a lost frame's cycle and a scripted phase's ask no law: they run through). Its
// law, named kSteppedLaw, reads the action Step was given; the observation is read from
// the phase between Steps, as that law would be given it.
class SteppedEpisode {
 public:
  explicit SteppedEpisode(EpisodeConfig config) : config_(std::move(config)) {}
  ~SteppedEpisode() { Abort(); }
  SteppedEpisode(const SteppedEpisode&) = delete;
  SteppedEpisode& operator=(const SteppedEpisode&) = delete;

  /// The one in flight now (one at a time in a process: its law reads the action), or null.
  static SteppedEpisode*& Current() {
    static SteppedEpisode* current = nullptr;
    return current;
  }

  /// Starts it; returns when the first observation is there or it has ended.
  void Begin() {
    if (Current() != nullptr) throw std::runtime_error("another episode is in flight in this process: close() it first");
    if (episode_ || finished_) throw std::runtime_error("an episode begins once");
    Current() = this;
    Guard([&] {
      renderer_ = &RendererFor(config_.episode);
      episode_ = std::make_unique<Episode>(config_, renderer_);
      episode_->Reset();
    });
  }
  /// Hands the action to the law and runs to the next observation or the end.
  void Step(const Eigen::VectorXd& action) {
    if (!running()) throw std::runtime_error("step() without an episode: reset() first (the last one ended)");
    action_ = action;
    ++cycle_;
    Guard([&] { episode_->Step(); });
  }
  /// Ends it now, before its law's step: "the environment was reset or closed".
  void Abort() {
    if (!running()) return;
    Guard([&] {
      episode_->Abort(EpisodeEnd{"controller_error", episode_->loop().phase_prefix() +
                                                         "the environment was reset or closed"});
    });
  }

  bool finished() const { return finished_; }
  bool has_twist_observation() const { return twist_.has_value(); }
  const TwistObservation& twist() const { return *twist_; }
  const TcpObservation& tcp() const { return *tcp_; }
  const std::string& record() const { return record_; }
  const std::string& error() const { return error_; }
  /// The action the law carries out this cycle (its law's, from Step).
  const Eigen::VectorXd& action() const { return action_; }

 private:
  bool running() const { return Current() == this && episode_ && !finished_; }

  // runs f, then on to the next cycle whose law is due, and keeps what that law will see;
  // at the end, the record (or why the episode could not run)
  template <typename F>
  void Guard(F f) {
    twist_.reset();
    tcp_.reset();
    try {
      f();
      while (!episode_->done() && !episode_->law_due()) episode_->Step();
      if (episode_->done()) {
        record_ = RunRecordJson(config_, episode_->Finish(), *renderer_).dump(1) + "\n";
        End();
      } else {
        Observe();
      }
    } catch (const std::exception& e) {
      error_ = e.what();
      End();
    }
  }
  void End() {
    finished_ = true;
    twist_.reset();
    tcp_.reset();
    episode_.reset();
    Current() = nullptr;
  }
  // what the due law is given, from its phase: a twist law's observation, or a TCP law's
  // Q, Q*, Sv and J (a fresh TCP law each phase: its cycles count from 0 again)
  void Observe() {
    const ServoPhase* phase = episode_->phase();
    if (episode_->phases_begun() != phases_seen_) {   // a new phase (its address may be the last one's)
      if (!dynamic_cast<const TwistPhase*>(phase)) cycle_ = 0;
      phases_seen_ = episode_->phases_begun();
    }
    if (const auto* twist = dynamic_cast<const TwistPhase*>(phase)) {
      twist_ = TwistObservation{twist->current(), twist->desired(), twist->believed(), cycle_,
                                episode_->loop().control_period(), config_.controller.params.value("depth", "none")};
    } else if (const auto* tcp = dynamic_cast<const TcpIncrementPhase*>(phase)) {
      tcp_ = TcpObservation{tcp->Q(), tcp->Q_star(), tcp->Sv(), tcp->J_model(), tcp->rotational(), cycle_};
    } else {
      throw std::logic_error("a law is due in a phase that is neither a twist nor a TCP-increment phase");
    }
  }

 public:
  // the renderer of this thread, made on first use and kept while episodes ask for its
  // image size and sampling (a process may hold one: harness/renderer.h)
  static std::unique_ptr<Renderer>& HeldRenderer() {
    static auto* renderer = new std::unique_ptr<Renderer>();
    return *renderer;
  }
  static Renderer& RendererFor(const LoopConfig& episode) {
    std::unique_ptr<Renderer>& r = HeldRenderer();
    if (r && (r->options().width != episode.width || r->options().height != episode.height ||
              r->options().multisamples != episode.multisamples)) {
      r.reset();
    }
    if (!r) {
      RenderOptions options;
      options.width = episode.width;
      options.height = episode.height;
      options.multisamples = episode.multisamples;
      r = std::make_unique<Renderer>(options);
    }
    return *r;
  }

 private:
  const EpisodeConfig config_;
  Renderer* renderer_ = nullptr;
  std::unique_ptr<Episode> episode_;
  bool finished_ = false;
  Eigen::VectorXd action_;
  int cycle_ = 0;                           // the law's cycle, as the stepped law counts
  int phases_seen_ = 0;
  std::optional<TwistObservation> twist_;
  std::optional<TcpObservation> tcp_;
  std::string record_, error_;
};

// --- the laws -------------------------------------------------------------------------

// the callable a law's `callable` names; none for a stepped episode's law, whose actions
// come from step() (and which exists only inside a stepped episode)
py::object LawCallable(const std::string& name) {
  if (name != kSteppedLaw) return BoundLaw(name);
  if (SteppedEpisode::Current() == nullptr) throw ConfigError("controller.callable: a stepped episode's law outside one");
  return py::object();
}

// an in-process law's per-cycle timeout (LawClock), as an external law's timeout_s
struct LawTimeout {
  double timeout_s = 10.0;
  template <typename V>
  void Describe(V& v) {
    v("timeout_s", timeout_s, "longest a call of the callable may take, s (it ends the episode as timeout; 10 by "
                              "default, for a first call that loads a model); (0, 60]");
  }
};

// a twist law that is a Python callable, obs (a dict) → the twist of E (6 numbers); or, named
// kSteppedLaw, the law of a stepped episode, whose twists come from step()
class PythonLaw : public Controller {
 public:
  struct Params : TwistLawParams, LawTimeout {
    std::string callable;          // the bound callable's name: its module and qualified name
    bool images = false;           // each camera's RGB image and the desired ones
    std::string depth = "none";    // none | scalar | dense (privileged), as protocol 2's

    template <typename V>
    void Describe(V& v) {
      TwistLawParams::Describe(v);
      v("callable", callable, "the Python callable, module and qualified name (servobench.run(config, law=f) binds it)");
      v("images", images, "pass each camera's RGB image (numpy, H×W×3 uint8) and the desired ones");
      v("depth", depth, "the depth passed: none, the scalar prior, or the dense maps and true points (privileged); "
                        "none | scalar | dense");
      LawTimeout::Describe(v);
    }
    void Validate() const { TwistLawParams::Validate(); }
  };

  PythonLaw(const Params& params, double control_period_s)
      : Controller(params, control_period_s), params_(params), stepped_(params.callable == kSteppedLaw) {
    ValidateConfig(params);
    callable_ = LawCallable(params.callable);
    if (callable_) clock_ = std::make_unique<LawClock>(params.timeout_s);
  }
  ~PythonLaw() override {
    if (!callable_) return;
    py::gil_scoped_acquire gil;
    clock_.reset();
    callable_ = py::object();
    objects_.Clear();
  }
  static ObservationNeeds Needs(const Params& p) {
    return {p.images, p.depth == "dense" ? DepthNeed::kDense : p.depth == "scalar" ? DepthNeed::kScalar : DepthNeed::kNone};
  }

  Eigen::VectorXd Features(const StereoBlobObservation& o) const override { return StackImageFeatures(o); }
  Eigen::MatrixXd InteractionMatrix(const StereoBlobObservation&, const StereoCalibration&) const override {
    return Eigen::MatrixXd(0, 6);
  }
  Eigen::VectorXd Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const override {
    return ImageFeatureError(s, s_star);
  }

  ControlStep Compute(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                      const StereoCalibration& calibration) const override {
    ControlStep step;
    step.features = Features(current);
    step.error = Error(step.features, Features(desired));
    step.interaction = Eigen::MatrixXd(0, 6);
    step.has_interaction = false;   // the callable's L (if any) is not the harness's to know
    if (stepped_) {
      step.twist_E = SteppedEpisode::Current()->action();
      return step;
    }
    TwistObservation o{current, desired, calibration, cycle_++, control_period_s(), params_.depth};
    const std::string name = "python law " + params_.callable;
    py::gil_scoped_acquire gil;
    try {
      const py::object answer = clock_->Call(callable_, objects_.Make(o), name, o.cycle);
      step.twist_E = FiniteNumbers(answer, 6, name + "'s twist");
    } catch (py::error_already_set& e) {
      // what the callable raised ends the episode, as an external law's failure does: its
      // type and message, on one line (the traceback stays Python's)
      throw LawFailure("controller_error", name + " raised " + OneLine(e));
    } catch (const ControllerProcessError& e) {
      throw LawFailure("controller_error", e.what());
    }
    return step;
  }

 private:
  Params params_;
  bool stepped_;
  py::object callable_;
  std::unique_ptr<LawClock> clock_;   // the callable's timeout
  mutable int cycle_ = 0;
  mutable ObservationObjects objects_;
};

// A TCP-increment law that is a Python callable (the head scenarios): obs = {cycle, Q,
// Q_star, Sv, J_model, rotational} as the external protocol's (numpy arrays), answer
// {"C": the increment of Sv, "done": bool}; or, named kSteppedLaw, a stepped episode's,
// whose C comes from step() and whose done is every TCP law's (the removable error within
// η). C is clipped as every TCP law's.
class PythonTcpLaw : public TcpServoLaw {
 public:
  struct Params : TcpServoConfig, LawTimeout {
    std::string callable;
    template <typename V>
    void Describe(V& v) {
      TcpServoConfig::Describe(v);
      v("callable", callable, "the Python callable, module and qualified name (servobench.run(config, law=f) binds it)");
      LawTimeout::Describe(v);
    }
  };
  explicit PythonTcpLaw(const Params& params)
      : TcpServoLaw(params), params_(params), stepped_(params.callable == kSteppedLaw) {
    ValidateConfig(params);
    callable_ = LawCallable(params.callable);
    if (callable_) clock_ = std::make_unique<LawClock>(params.timeout_s);
  }
  ~PythonTcpLaw() override {
    if (!callable_) return;
    py::gil_scoped_acquire gil;
    clock_.reset();
    callable_ = py::object();
  }

  TcpServoStep Step(const Eigen::VectorXd& Q, const Eigen::VectorXd& Q_star, const Eigen::VectorXd& Sv,
                    const Eigen::MatrixXd& J_model, const std::vector<bool>& rotational) override {
    TcpServoStep step;
    step.error = Q - Q_star;   // s − s*, as every law's
    step.J = J_model;
    RankAndCondition(J_model, &step.rank, &step.condition);
    if (stepped_) {
      step.C = SteppedEpisode::Current()->action();
      const Eigen::VectorXd removable = ProjectionServoStep(J_model, Q_star, Q, 1.0, 0.0);
      step.within_eta = (J_model * removable).norm() <= config().eta_px;
    } else {
      const TcpObservation o{Q, Q_star, Sv, J_model, rotational, cycle_++};
      const std::string name = "python law " + params_.callable;
      py::gil_scoped_acquire gil;
      try {
        const py::object answer = clock_->Call(callable_, TcpObjects(o), name, o.cycle);
        if (!py::isinstance<py::dict>(answer) || !answer.contains("C") || !answer.contains("done") ||
            !py::isinstance<py::bool_>(answer["done"])) {
          throw ControllerProcessError(name + " returned no {\"C\": [...], \"done\": true|false}");
        }
        step.C = FiniteNumbers(answer["C"], static_cast<int>(Sv.size()), name + "'s C");
        step.within_eta = answer["done"].cast<bool>();
      } catch (py::error_already_set& e) {
        throw ControllerProcessError(name + " raised " + OneLine(e));
      }
    }
    if (step.C.size() != Sv.size()) {
      throw ControllerProcessError("the increment C has " + std::to_string(step.C.size()) + " numbers, not " +
                                   std::to_string(Sv.size()));
    }
    for (int i = 0; i < step.C.size(); ++i) {   // the same limits as every TCP law's
      const double limit = i < static_cast<int>(rotational.size()) && rotational[i] ? config().max_step_rad
                                                                                       : config().max_step_m;
      step.C[i] = std::max(-limit, std::min(limit, step.C[i]));
    }
    return step;
  }

 protected:
  Eigen::MatrixXd Jacobian(const Eigen::VectorXd&, const Eigen::VectorXd&, const Eigen::MatrixXd& J_model) override {
    return J_model;
  }

 private:
  Params params_;
  bool stepped_;
  py::object callable_;
  std::unique_ptr<LawClock> clock_;   // the callable's timeout
  int cycle_ = 0;
};

// the stepped episode as Python sees it (servobench/env.py): begin() and step(action)
// return the next observation (a dict), or None once the episode has ended, whose record()
// (JSON text) or error() then says how
class PyStepped {
 public:
  explicit PyStepped(const std::string& config_text)
      : episode_(std::make_unique<SteppedEpisode>(EpisodeConfigFromJson(nlohmann::json::parse(config_text), "$"))) {}
  py::object Begin() {
    episode_->Begin();
    return Observation();
  }
  /// Checks the action (one axis of the law's size, finite numbers; it is read, never
  /// written) and steps with it. Here rather than in Python: env.step's cost is the loop's.
  py::object Step(const py::object& action) {
    if (episode_->finished()) throw std::runtime_error("step() without an episode: reset() first (the last one ended)");
    const bool twist = episode_->has_twist_observation();
    const py::ssize_t n = twist ? 6 : static_cast<py::ssize_t>(episode_->tcp().Sv.size());
    const std::string what = twist ? "the twist (v, ω) of E" : "the increment C of Sv";
    const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(action);
    if (!a) throw py::value_error("action: " + what + " must be numbers");
    if (a.ndim() != 1 || a.shape(0) != n) {
      std::string shape = "(";
      for (py::ssize_t d = 0; d < a.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(a.shape(d));
      throw py::value_error("action: " + what + " has shape (" + std::to_string(n) + ",), not " + shape +
                            (a.ndim() == 1 ? ",)" : ")"));
    }
    Eigen::VectorXd v(n);
    for (py::ssize_t i = 0; i < n; ++i) v[i] = a.at(i);
    if (!v.allFinite()) {
      throw py::value_error("action: " + what + " must be finite, got " + std::string(py::str(py::list(a))));
    }
    episode_->Step(v);
    return Observation();
  }
  /// The mean distance (px) of the current points from the desired ones, over cameras and
  /// points: the environment's default reward, divided by the image diagonal.
  double FeatureErrorPx() const {
    if (episode_->finished()) return std::nan("");
    if (!episode_->has_twist_observation()) {
      const TcpObservation& o = episode_->tcp();
      return std::sqrt((o.Q - o.Q_star).squaredNorm() / std::max<Eigen::Index>(1, o.Q.size()));
    }
    const TwistObservation& o = episode_->twist();
    double sum = 0;
    int count = 0;
    for (size_t i = 0; i < o.current.blobs.size() && i < o.desired.blobs.size(); ++i) {
      for (int c = 0; c < o.current.cameras; ++c) {
        sum += std::hypot(o.current.blobs[i].image[c].u - o.desired.blobs[i].image[c].u,
                          o.current.blobs[i].image[c].v - o.desired.blobs[i].image[c].v);
        ++count;
      }
    }
    return count ? sum / count : 0.0;
  }
  void Abort() { episode_->Abort(); }
  bool finished() const { return episode_->finished(); }
  std::string record() const { return episode_->record(); }
  std::string error() const { return episode_->error(); }

 private:
  py::object Observation() {
    if (episode_->finished()) {
      objects_.Clear();
      return py::none();
    }
    if (episode_->has_twist_observation()) return objects_.Make(episode_->twist());
    return TcpObjects(episode_->tcp());
  }
  std::unique_ptr<SteppedEpisode> episode_;
  ObservationObjects objects_;
};

void RefuseWhileStepping() {
  if (SteppedEpisode::Current() != nullptr) {
    throw std::runtime_error("an environment's episode is in flight in this process: close() it (or let it end) first");
  }
}

// the registries' descriptions and resolution: scenarios(), laws(), metrics(), resolve()
void BindRegistries(py::module_& m) {
  // the declarations as `servobench describe --json` prints them (bench/describe_command.h)
  m.def("scenarios", [] { return Declarations()["scenarios"].dump(); });
  m.def("laws", [] { return Declarations()["laws"].dump(); });
  m.def("metrics", [] { return Declarations()["metrics"].dump(); });
  m.def("image_perturbations", [] { return Declarations()["image_perturbations"].dump(); });
  m.def(
      "resolve",
      [](const std::string& config_text) {
        const EpisodeConfig config = EpisodeConfigFromJson(nlohmann::json::parse(config_text), "$");
        const ScenarioEntry& scenario = Scenarios().Find(config.scenario);
        nlohmann::json out = {{"config", EpisodeConfigToJson(config)},
                              {"command", scenario.command == CommandKind::kTwist ? "twist" : "tcp_increment"}};
        if (const std::optional<Observables> o = scenario.observables(config.scenario_params)) {
          out["observables"] = {{"cameras", o->cameras}, {"points", o->points}};
        }
        return out.dump();
      },
      "The configuration resolved and validated as run() would run it, what its scenario observes, and its command.");
}

// episodes: run(), sweep(), stepped episodes, and the callables in-process laws name
void BindEpisodes(py::module_& m) {
  m.def(
      "run",
      [](const std::string& config_text) {
        RefuseWhileStepping();
        const EpisodeConfig config = EpisodeConfigFromJson(nlohmann::json::parse(config_text), "$");
        if (config.controller.params.contains("command")) {   // a law in another process: allowed?
          CheckCommandAllowed(config.controller.params.value("command", ""), "the configuration");
        }
        Renderer& renderer = SteppedEpisode::RendererFor(config.episode);
        const EpisodeRecord record = RunEpisode(config, renderer);
        return RunRecordJson(config, record, renderer).dump(1) + "\n";   // as `servobench run` writes it
      },
      "One episode of a configuration (JSON text); its record as `servobench run` writes it.");
  m.def(
      "sweep",
      [](const std::string& spec_path, const std::string& out, int jobs, bool force) {
        RefuseWhileStepping();
        SweepOptions options;
        options.spec = spec_path;
        options.out_dir = out;
        options.jobs = jobs;
        options.force = force;
        options.quiet = true;
        // the workers, forked from this process, make renderers of their own
        SteppedEpisode::HeldRenderer().reset();
        RunSweep(options);
      },
      py::arg("spec"), py::arg("out"), py::arg("jobs") = 0, py::arg("force") = false,
      "Every episode of a sweep spec (a path; empty: the default spec) into the folder out.");
  py::class_<PyStepped>(m, "SteppedEpisode",
                        "An episode stepped from Python (its law named servobench.env.Env.step): begin() and "
                        "step(action) give the next observation, or None once it has ended (then record(), error())")
      .def(py::init<const std::string&>())
      .def("begin", &PyStepped::Begin)
      .def("step", &PyStepped::Step)
      .def("feature_error_px", &PyStepped::FeatureErrorPx)
      .def("abort", &PyStepped::Abort)
      .def_property_readonly("finished", &PyStepped::finished)
      .def("record", &PyStepped::record)
      .def("error", &PyStepped::error);
  m.def(
      "suite_spec",
      [](const std::string& suite, const std::string& controllers_json, bool quick) {
        nlohmann::json controllers = nlohmann::json::array();
        for (const nlohmann::json& c : nlohmann::json::parse(controllers_json)) {
          controllers.push_back(ControllerEntry(c.is_string() ? c.get<std::string>() : c.dump()));
        }
        std::vector<std::string> not_applicable;
        const nlohmann::json spec = SuiteSpec(LoadSuite(suite), controllers, quick, &not_applicable);
        py::list reasons;
        for (const std::string& n : not_applicable) reasons.append(n);
        return py::make_tuple(spec.dump(), reasons);
      },
      py::arg("suite"), py::arg("controllers"), py::arg("quick"));
  m.def("scorecard", [](const std::string& dir) {
    const nlohmann::json card = Scorecard(dir);
    WriteFileAtomically(dir + "/scorecard.json", card.dump(1) + "\n");
    return card.dump();
  });
  m.def(
      "set_policy",
      [](bool allow_commands, bool allow_plugins) {
        SetCommandPolicy({}, allow_commands);
        SetPluginPolicy({}, allow_plugins);
      },
      py::arg("allow_commands"), py::arg("allow_plugins"),
      "What configurations, specs and folders may run from now on: their external laws' commands, their plug-ins "
      "(the command line's --allow-commands and --allow-plugins).");
  m.def("bind_law", [](const std::string& name, py::object callable) { BoundLaws()[name] = std::move(callable); });
  m.def("unbind_law", [](const std::string& name) { BoundLaws().erase(name); });
}

}  // namespace
}  // namespace servobench

PYBIND11_MODULE(_servobench, m) {
  using namespace servobench;
  m.doc() = "servobench's C++ core (use the servobench package)";
  static const bool registered =
      Controllers().Register(LawEntryFor<PythonLaw>(
          "python", "a Python callable in this process (servobench.run(config, law=f)): protocol 2's observation, "
                    "numpy images")) &&
      TcpServoLaws().Register(LawEntryFor<PythonTcpLaw>(
          "python", "a Python callable in this process (servobench.run(config, law=f)): Q, Q*, Sv, J → {C, done}"));
  (void)registered;

  LawTimedOutType() = py::register_exception<LawTimedOut>(m, "LawTimedOut", PyExc_TimeoutError);
  BindRegistries(m);
  BindEpisodes(m);
}
