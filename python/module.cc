// _servobench: the C++ side of `import servobench` (python/servobench/__init__.py is the
// rest): the registries' descriptions, one episode run as `servobench run` runs it (its
// record the same JSON), a sweep as `servobench sweep` runs it, and twist laws that are
// Python callables in this process ("python": the loop calls them each cycle with protocol
// 2's observation as Python objects, images as numpy arrays, no subprocess).
//
// JSON crosses as text: the records are the CLI's, byte for byte, and json.loads turns them
// into dicts; ConfigError and UsageError (std::invalid_argument) arrive as ValueError.
//
// Every episode runs on one thread of the module's own (EpisodeThread): the renderer's EGL
// context is current on the thread that made it, and a process holds one renderer, so the
// episodes of run() and of the environments (servobench/env.py, which steps an episode
// from Python while it waits in its law) all run there. Python code waiting on an episode
// releases the GIL; the law takes it to call the callable.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "bench/run_record.h"
#include "bench/sweep.h"
#include "controllers/blob2d.h"
#include "controllers/external.h"
#include "controllers/registry.h"
#include "harness/episode.h"
#include "harness/metrics.h"
#include "harness/renderer.h"
#include "harness/scenario.h"

namespace py = pybind11;

namespace servobench {
namespace {

// the callables in-process laws name, by the name the record gives them ("module.qualname")
std::map<std::string, py::object>& BoundLaws() {
  static auto* laws = new std::map<std::string, py::object>();   // never destroyed: outlives the interpreter's teardown
  return *laws;
}

// a twist law that is a Python callable: obs (a dict) → the twist of E, 6 numbers
class PythonLaw : public Controller {
 public:
  struct Params : TwistLawParams {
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
    }
    void Validate() const {
      TwistLawParams::Validate();
      Require(depth == "none" || depth == "scalar" || depth == "dense",
              "depth: unknown depth '" + depth + "' (known: none, scalar, dense)");
    }
  };

  PythonLaw(const Params& params, double control_period_s) : Controller(params, control_period_s), params_(params) {
    params.Validate();
    py::gil_scoped_acquire gil;   // made on the episode thread
    const auto bound = BoundLaws().find(params.callable);
    if (bound == BoundLaws().end()) {
      throw ConfigError("controller.callable: no Python callable '" + params.callable +
                        "' is bound here (servobench.run(config, law=f) and sweep(..., laws=...) bind them)");
    }
    callable_ = bound->second;
  }
  ~PythonLaw() override {
    py::gil_scoped_acquire gil;
    callable_ = py::object();
    desired_images_ = desired_points_ = calibration_ = py::object();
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
    const std::string name = "python law " + params_.callable;
    py::gil_scoped_acquire gil;
    try {
      // protocol 2's observation (ObservationMessage), built as Python objects directly:
      // the points as numpy arrays, what does not change in an episode made once
      py::dict obs;
      obs["cycle"] = cycle_++;
      obs["period_s"] = control_period_s();
      obs["cameras"] = current.cameras;
      obs["points"] = Points(current);
      if (desired_points_.is_none()) desired_points_ = Points(desired);
      obs["desired_points"] = desired_points_;
      const std::string calibration_text = CalibrationJson(calibration, current.cameras).dump();
      if (calibration_text != calibration_text_) {
        calibration_text_ = calibration_text;
        calibration_ = py::module_::import("json").attr("loads")(calibration_text);
      }
      obs["calibration"] = calibration_;
      if (current.oriented_blobs) {   // the pliers' blobs and stereo estimates, as protocol 2's
        const nlohmann::json message = ObservationMessage(current, desired, 0, 0, "none");
        obs["blobs"] = py::module_::import("json").attr("loads")(message["blobs"].dump());
        obs["desired_blobs"] = py::module_::import("json").attr("loads")(message["desired_blobs"].dump());
      }
      if (params_.depth == "scalar") obs["depth_prior_m"] = current.depth_prior_m;
      if (params_.depth == "dense" && !current.true_p_E.empty()) {
        py::array_t<double> points({static_cast<py::ssize_t>(current.true_p_E.size()), py::ssize_t{3}});
        for (size_t i = 0; i < current.true_p_E.size(); ++i) {
          for (int k = 0; k < 3; ++k) points.mutable_at(i, k) = current.true_p_E[i][k];
        }
        obs["true_points_E"] = points;   // privileged, as the depth maps
      }
      if (!current.images.empty()) {
        obs["images"] = Images(current.images);
        if (desired_images_.is_none()) desired_images_ = Images(desired.images);
        obs["desired_images"] = desired_images_;
      }
      if (!current.depth_m.empty()) obs["depth_m"] = DepthMaps(current.depth_m);
      const py::object answer = callable_(obs);
      const py::array_t<double, py::array::c_style | py::array::forcecast> twist(answer);
      if (twist.size() != 6) {
        throw LawFailure("controller_error", name + " returned " + std::to_string(twist.size()) +
                                                 " numbers, not the 6 of a twist (v, ω) of E");
      }
      for (int i = 0; i < 6; ++i) {
        if (!std::isfinite(twist.at(i))) throw LawFailure("controller_error", name + " returned a twist that is not finite");
        step.twist_E[i] = twist.at(i);
      }
    } catch (py::error_already_set& e) {
      // what the callable raised ends the episode, as an external law's failure does: its
      // type and message, on one line (the traceback stays Python's)
      std::string what = py::str(e.type().attr("__name__"));
      what += ": " + std::string(py::str(e.value()));
      for (char& c : what) c = c == '\n' ? ' ' : c;
      throw LawFailure("controller_error", name + " raised " + what);
    }
    return step;
  }

 private:
  // each camera's points (u, v), shape (cameras, points, 2)
  static py::array_t<double> Points(const StereoBlobObservation& o) {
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

  // a read-only numpy view of a cv::Mat that it keeps alive (cv::Mat counts references)
  static py::array View(const cv::Mat& mat, std::vector<py::ssize_t> shape, std::vector<py::ssize_t> strides,
                        const unsigned char* first, const py::dtype& dtype) {
    auto* held = new cv::Mat(mat);
    py::capsule owner(held, [](void* p) { delete static_cast<cv::Mat*>(p); });
    py::array view(dtype, shape, strides, first - mat.data + held->data, owner);
    py::detail::array_proxy(view.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
    return view;
  }

  // each depth map, H×W float32 metres, a view
  static py::list DepthMaps(const std::vector<cv::Mat>& maps) {
    py::list out;
    for (const cv::Mat& d : maps) {
      if (d.type() != CV_32F || !d.isContinuous()) throw std::logic_error("python law: a depth map not continuous float");
      out.append(View(d, {d.rows, d.cols}, {static_cast<py::ssize_t>(d.step[0]), py::ssize_t{4}}, d.data,
                      py::dtype::of<float>()));
    }
    return out;
  }

  // each image as a read-only RGB numpy view of the loop's own BGR image, no copy: the
  // channel axis runs backwards from the pixel's last byte (strides (3W, 3, −1)); the
  // view holds the image (cv::Mat counts references), so it stays valid however long it
  // is kept. np.ascontiguousarray makes a forward copy for libraries that need one.
  static py::list Images(const std::vector<cv::Mat>& bgr_images) {
    py::list images;
    for (const cv::Mat& bgr : bgr_images) {
      if (bgr.type() != CV_8UC3 || !bgr.isContinuous()) throw std::logic_error("python law: an image not continuous BGR");
      images.append(View(bgr, {bgr.rows, bgr.cols, 3}, {static_cast<py::ssize_t>(bgr.step[0]), 3, -1}, bgr.data + 2,
                         py::dtype::of<uint8_t>()));
    }
    return images;
  }

  Params params_;
  py::object callable_;
  mutable int cycle_ = 0;
  // what does not change within an episode (one law serves one), made on the first cycle
  mutable py::object desired_images_ = py::none(), desired_points_ = py::none(), calibration_ = py::none();
  mutable std::string calibration_text_;
};

// The one thread every episode runs on (see the top): jobs in order, each to its end.
class EpisodeThread {
 public:
  static EpisodeThread& Get() {
    static auto* thread = new EpisodeThread();   // never destroyed: it may be waiting at exit
    return *thread;
  }
  /// Runs job there, then done(its error, or null) there too.
  void Post(std::function<void()> job) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      jobs_.push_back(std::move(job));
    }
    wake_.notify_one();
  }
  /// Runs job there and waits for it, the GIL released meanwhile; its exception rethrown here.
  template <typename T>
  T Run(std::function<T()> job) {
    auto task = std::make_shared<std::packaged_task<T()>>(std::move(job));
    std::future<T> result = task->get_future();
    {
      py::gil_scoped_release no_gil;
      Post([task] { (*task)(); });
      result.wait();
    }
    return result.get();
  }

 private:
  EpisodeThread() : thread_([this] { Loop(); }) { thread_.detach(); }
  void Loop() {
    for (;;) {
      std::function<void()> job;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [this] { return !jobs_.empty(); });
        job = std::move(jobs_.front());
        jobs_.pop_front();
      }
      job();
    }
  }
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> jobs_;
  std::thread thread_;
};

// the renderer of the episode thread, made on first use and kept while episodes ask for its
// image size and sampling (a process may hold one: harness/renderer.h)
std::unique_ptr<Renderer>& HeldRenderer() {
  static auto* renderer = new std::unique_ptr<Renderer>();
  return *renderer;
}

Renderer& RendererFor(const LoopConfig& episode) {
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

// one episode of a configuration on the episode thread: its record as `servobench run` writes it
std::string RunOnThisThread(const EpisodeConfig& config) {
  Renderer& renderer = RendererFor(config.episode);
  const EpisodeRecord record = RunEpisode(config, renderer);
  return RunRecordJson(config, record, renderer).dump(1) + "\n";
}

// A one-way hand-over of Python objects between two threads, the GIL released while one
// waits: the environment's law (episode thread) and step() (the caller's) trade each
// cycle's observation and action through two of them, with less to do than queue.Queue
class Mailbox {
 public:
  ~Mailbox() {
    py::gil_scoped_acquire gil;
    items_.clear();
  }
  void Put(py::object item) {   // with the GIL
    {
      std::lock_guard<std::mutex> lock(mutex_);
      items_.push_back(std::move(item));
    }
    ready_.notify_one();
  }
  py::object Get() {   // with the GIL, which it releases while it waits
    py::object item;
    {
      py::gil_scoped_release no_gil;
      // the item is moved out under the lock and without the GIL (a move touches no
      // reference count), so no thread ever holds the lock while it waits for the GIL
      std::unique_lock<std::mutex> lock(mutex_);
      ready_.wait(lock, [this] { return !items_.empty(); });
      item = std::move(items_.front());
      items_.pop_front();
    }
    return item;
  }

 private:
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<py::object> items_;
};

// a registry's laws or scenarios with their parameters, as JSON text
nlohmann::json ParametersJson(const std::vector<ParameterDoc>& parameters) {
  nlohmann::json out = nlohmann::json::array();
  for (const ParameterDoc& p : parameters) {
    out.push_back({{"path", p.path}, {"type", p.type}, {"default", p.default_value}, {"range", p.range}, {"doc", p.doc}});
  }
  return out;
}

template <typename Registry>
void AppendLaws(const Registry& registry, const char* kind, nlohmann::json* out) {
  for (const auto& law : registry.entries()) {
    out->push_back({{"name", law.name}, {"kind", kind}, {"description", law.description},
                    {"parameters", ParametersJson(law.parameters)}});
  }
}

}  // namespace
}  // namespace servobench

PYBIND11_MODULE(_servobench, m) {
  using namespace servobench;
  m.doc() = "servobench's C++ core (use the servobench package)";
  static const bool registered = Controllers().Register(LawEntryFor<PythonLaw>(
      "python", "a Python callable in this process (servobench.run(config, law=f)): protocol 2's observation, numpy images"));
  (void)registered;

  m.def("scenarios", [] {
    nlohmann::json out = nlohmann::json::array();
    for (const ScenarioEntry& s : Scenarios().entries()) {
      out.push_back({{"name", s.name},
                     {"description", s.description},
                     {"command", s.command == CommandKind::kTwist ? "twist" : "tcp_increment"},
                     {"default_controller", s.default_controller},
                     {"parameters", ParametersJson(s.parameters)}});
    }
    return out.dump();
  });
  m.def("laws", [] {
    nlohmann::json out = nlohmann::json::array();
    AppendLaws(Controllers(), "twist", &out);
    AppendLaws(TcpServoLaws(), "tcp_increment", &out);
    return out.dump();
  });
  m.def(
      "run",
      [](const std::string& config_text) {
        const EpisodeConfig config = EpisodeConfigFromJson(nlohmann::json::parse(config_text), "$");
        return EpisodeThread::Get().Run<std::string>([config] { return RunOnThisThread(config); });
      },
      "One episode of a configuration (JSON text); its record as `servobench run` writes it.");
  m.def(
      "start",
      [](const std::string& config_text, py::object done) {
        const EpisodeConfig config = EpisodeConfigFromJson(nlohmann::json::parse(config_text), "$");
        auto on_done = std::make_shared<py::object>(std::move(done));
        EpisodeThread::Get().Post([config, on_done] {
          std::string record, error;
          try {
            record = RunOnThisThread(config);
          } catch (const std::exception& e) {
            error = e.what();
          }
          py::gil_scoped_acquire gil;
          try {
            (*on_done)(record, error);
          } catch (py::error_already_set& e) {
            e.discard_as_unraisable("servobench: an episode's done callback");
          }
          *on_done = py::object();
        });
      },
      py::arg("config"), py::arg("done"),
      "Starts one episode on the episode thread and returns; done(record, error) is called there at its end "
      "(record: its JSON text; error: why it could not run).");
  m.def(
      "sweep",
      [](const std::string& spec_path, const std::string& out, int jobs, bool force) {
        SweepOptions options;
        options.spec = spec_path;
        options.out_dir = out;
        options.jobs = jobs;
        options.force = force;
        options.quiet = true;
        // the workers, forked from this process, make renderers of their own: this one goes,
        // on the thread whose context it is
        EpisodeThread::Get().Run<int>([] {
          HeldRenderer().reset();
          return 0;
        });
        RunSweep(options);
      },
      py::arg("spec"), py::arg("out"), py::arg("jobs") = 0, py::arg("force") = false,
      "Every episode of a sweep spec (a path; empty: the default spec) into the folder out.");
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
  m.def("metrics", [] {
    nlohmann::json out = nlohmann::json::array();
    for (const MetricSpec& metric : DeclaredMetrics()) {
      out.push_back({{"name", metric.name}, {"unit", metric.unit}, {"better", BetterName(metric.better)},
                     {"description", metric.description}});
    }
    return out.dump();
  });
  py::class_<Mailbox>(m, "Mailbox", "A hand-over of objects between two threads (put; get waits, the GIL released)")
      .def(py::init<>())
      .def("put", &Mailbox::Put)
      .def("get", &Mailbox::Get);
  m.def("bind_law", [](const std::string& name, py::object callable) { BoundLaws()[name] = std::move(callable); });
  m.def("unbind_law", [](const std::string& name) { BoundLaws().erase(name); });
}
