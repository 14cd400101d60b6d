// datnav.evaluate(): datnav eval's runner driven from Python, with Python agents.
#include "core.h"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace datnav::python {

namespace {

py::dict episode_spec_dict(const EpisodeSpec& e) {
  py::dict d;
  d["episode_id"] = e.episode_id;
  d["scene_id"] = e.scene_id;
  d["room_type"] = e.room_type;
  d["target"] = e.target;
  d["target_name"] = e.target_name;
  d["seed"] = e.seed;
  return d;
}

// What one datnav.evaluate() call shares with the agents the runner makes.
struct Evaluation {
  py::object agent;  // the user's agent: an object, a class or a function
  enum class Kind { Object, Class, Function } kind = Kind::Object;
  std::string name;
  int workers = 1;
  int made = 0;  // agents made so far (the first is the runner's check, then one per worker)
  std::atomic<bool> stop{false};
  std::mutex mutex;
  py::object error_type, error_value, error_trace;  // the first exception an agent raised
  std::set<std::string> cut_short;                  // episodes ended by the stop, not by the agent
};

std::mutex g_evaluate_mutex;  // one evaluate() at a time
// The running evaluate()'s; set before its runner starts, cleared after it ends.
Evaluation* g_evaluation = nullptr;

class PythonAgent : public Agent {
 public:
  PythonAgent(Evaluation& evaluation, py::object instance)
      : evaluation_(evaluation), instance_(std::move(instance)) {
    if (evaluation_.kind != Evaluation::Kind::Function) {
      act_ = instance_.attr("act");
      if (py::hasattr(instance_, "reset")) reset_ = instance_.attr("reset");
    } else {
      act_ = instance_;
    }
  }
  ~PythonAgent() override {
    py::gil_scoped_acquire gil;
    act_ = py::object();
    reset_ = py::object();
    instance_ = py::object();
  }

  void reset(const EpisodeSpec& episode) override {
    episode_ = episode.episode_id;
    if (evaluation_.stop) return;
    py::gil_scoped_acquire gil;
    try {
      if (reset_) reset_(episode_spec_dict(episode));
    } catch (py::error_already_set& e) {
      fail(e);
    }
  }

  Action act(const Observation& o) override {
    if (evaluation_.stop) return stop_episode();
    py::gil_scoped_acquire gil;
    try {
      const ObsLayout l = ObsLayout::of(o);
      ObsArrays arrays(l, 0);
      write_observation(o, l, arrays.pointers(), 0);
      py::dict obs = arrays.to_dict();
      obs["target_name"] = o.target_name;
      py::object action = act_(obs);
      return parse_action_object(action);
    } catch (py::error_already_set& e) {
      fail(e);
    } catch (const UserError& e) {
      // A bad action: raised from evaluate() as datnav.Error.
      PyErr_SetString(g_error_type, ("agent " + evaluation_.name + ": " + e.what()).c_str());
      py::error_already_set error;
      fail(error);
    }
    return stop_episode();
  }

  std::string name() const override { return evaluation_.name; }
  bool needs_images() const override { return true; }

 private:
  Action stop_episode() {
    std::lock_guard<std::mutex> lock(evaluation_.mutex);
    evaluation_.cut_short.insert(episode_);
    return Action::Done;
  }
  void fail(py::error_already_set& e) {  // holds the GIL
    std::lock_guard<std::mutex> lock(evaluation_.mutex);
    evaluation_.cut_short.insert(episode_);
    if (!evaluation_.error_type) {
      evaluation_.error_type = e.type();
      evaluation_.error_value = e.value();
      evaluation_.error_trace = e.trace();
    }
    evaluation_.stop = true;
  }

  Evaluation& evaluation_;
  py::object instance_, act_, reset_;
  std::string episode_;
};

// A worker's agent when its Python agent could not be made: ends each episode
// at once (the run is stopping; those records are removed).
class StoppedAgent : public Agent {
 public:
  explicit StoppedAgent(Evaluation& evaluation) : evaluation_(evaluation) {}
  void reset(const EpisodeSpec& episode) override { episode_ = episode.episode_id; }
  Action act(const Observation&) override {
    std::lock_guard<std::mutex> lock(evaluation_.mutex);
    evaluation_.cut_short.insert(episode_);
    return Action::Done;
  }
  std::string name() const override { return evaluation_.name; }

 private:
  Evaluation& evaluation_;
  std::string episode_;
};

}  // namespace

Expected<std::unique_ptr<Agent>> make_python_agent(const std::string&) {
  Evaluation* e = g_evaluation;
  if (!e) return make_error("agent \"python:\"", "only datnav.evaluate() makes Python agents");
  py::gil_scoped_acquire gil;
  const int n = e->made++;
  try {
    py::object instance;
    switch (e->kind) {
      case Evaluation::Kind::Class:
        instance = e->agent();
        break;
      case Evaluation::Kind::Object:
        // One worker uses the object itself; more each get a deep copy (an
        // agent keeps per-episode state, and workers run episodes at once).
        instance = (e->workers == 1 || n == 0)
                       ? e->agent
                       : py::module_::import("copy").attr("deepcopy")(e->agent);
        break;
      case Evaluation::Kind::Function:
        instance = e->agent;
        break;
    }
    return std::unique_ptr<Agent>(new PythonAgent(*e, std::move(instance)));
  } catch (py::error_already_set& error) {
    // The runner's first agent (its check) fails the run with a message; a
    // worker's (the runner cannot take an error there) stops the run and
    // evaluate() re-raises the exception.
    if (n == 0)
      return make_error("agent " + e->name, std::string("could not be made: ") + error.what());
    std::lock_guard<std::mutex> lock(e->mutex);
    if (!e->error_type) {
      e->error_type = error.type();
      e->error_value = error.value();
      e->error_trace = error.trace();
    }
    e->stop = true;
    return std::unique_ptr<Agent>(new StoppedAgent(*e));
  }
}

// Removes the records of episodes an agent's exception cut short.
void drop_records(const std::string& file, const std::set<std::string>& episodes) {
  if (episodes.empty()) return;
  std::ifstream in(file);
  std::string line, kept;
  while (std::getline(in, line)) {
    try {
      if (episodes.count(nlohmann::json::parse(line).value("episode_id", ""))) continue;
    } catch (const nlohmann::json::exception&) {
    }
    kept += line + "\n";
  }
  in.close();
  auto written = write_file_atomic(file, kept);
  if (!written) raise(written.error());
}

py::dict evaluate(const py::object& agent, const std::string& scenes, const std::string& episodes,
                  const std::string& out, int workers, const std::string& cache, std::uint64_t seed,
                  const py::object& size, bool render, const py::object& max_steps, bool resume,
                  bool progress, const std::string& device, const py::object& name,
                  bool cull_back_faces, const py::object& detector, bool sample) {
  RunConfig config;
  // detector=None: oracle, or the detector a DAT checkpoint records (as `datnav eval`
  // without --detector).
  config.follow_agent_detector = detector.is_none();
  apply_detector_spec(
      unwrap(parse_detector_spec(detector.is_none() ? "oracle" : detector.cast<std::string>())),
      config.environment);
  config.sample = sample;
  config.episodes_file = episodes;
  config.out = out;
  config.workers = workers;
  config.seed = seed;
  config.render = render;
  config.resume = resume;
  if (progress) config.progress = draw_run_progress;
  config.warning = print_run_warning;
  config.max_steps = max_steps.is_none() ? 0 : max_steps.cast<int>();
  config.environment.render_config.egl.device = device;
  config.environment.render_config.cull_back_faces = cull_back_faces;
  config.follow_agent_image_size = size.is_none();
  config.environment.render_config.set_image_size(size.is_none() ? 300 : size.cast<int>());
  // `scenes` is a scene library, or a state cache (folders with cache.json).
  bool scenes_is_cache = false;
  if (cache.empty()) {
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(scenes, ec))
      if (is_cache_dir(entry.path().string())) scenes_is_cache = true;
  }
  if (!cache.empty() || scenes_is_cache) {
    config.cache_dir = cache.empty() ? scenes : cache;
  } else {
    config.scenes_dir = scenes;
  }
  if (config.scenes_dir.empty() && config.cache_dir.empty())
    raise("evaluate", "give scenes (a scene library) or cache (a state cache)");

  Evaluation evaluation;
  if (py::isinstance<py::str>(agent)) {
    config.agent = agent.cast<std::string>();  // a built-in spec: random, oracle, ...
  } else {
    evaluation.agent = agent;
    if (py::isinstance<py::type>(agent)) {
      evaluation.kind = Evaluation::Kind::Class;
    } else if (py::hasattr(agent, "act")) {
      evaluation.kind = Evaluation::Kind::Object;
    } else if (PyCallable_Check(agent.ptr())) {
      evaluation.kind = Evaluation::Kind::Function;
    } else {
      raise("agent",
            "expected an agent spec string, an object with act(obs) (and reset(episode)), "
            "a class of such objects, or a function obs -> action");
    }
    if (!name.is_none()) {
      evaluation.name = name.cast<std::string>();
    } else if (py::hasattr(agent, "name") && py::isinstance<py::str>(agent.attr("name"))) {
      evaluation.name = agent.attr("name").cast<std::string>();
    } else {
      evaluation.name = py::str(evaluation.kind == Evaluation::Kind::Object
                                    ? agent.attr("__class__").attr("__name__")
                                    : agent.attr("__name__"));
    }
    evaluation.workers = workers;
    config.agent = "python:" + evaluation.name;
  }

  std::optional<Expected<RunSummary>> result;
  {
    std::unique_lock<std::mutex> lock(g_evaluate_mutex, std::defer_lock);
    {
      py::gil_scoped_release release;
      lock.lock();
    }
    g_evaluation = &evaluation;
    // The runner on its own thread; this one watches for Ctrl-C.
    std::atomic<bool> finished{false};
    std::thread runner;
    {
      py::gil_scoped_release release;
      runner = std::thread([&] {
        result.emplace(run_evaluation(config, &evaluation.stop));
        finished = true;
      });
      while (!finished) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        py::gil_scoped_acquire gil;
        if (PyErr_CheckSignals() != 0) {
          py::error_already_set error;
          std::lock_guard<std::mutex> guard(evaluation.mutex);
          if (!evaluation.error_type) {
            evaluation.error_type = error.type();
            evaluation.error_value = error.value();
            evaluation.error_trace = error.trace();
          }
          evaluation.stop = true;
        }
      }
      runner.join();
    }
    g_evaluation = nullptr;
  }
  if (evaluation.error_type) {
    drop_records(out, evaluation.cut_short);
    PyErr_Restore(evaluation.error_type.release().ptr(), evaluation.error_value.release().ptr(),
                  evaluation.error_trace.release().ptr());
    throw py::error_already_set();
  }
  const RunSummary s = unwrap(std::move(*result));
  py::dict d;
  d["total"] = s.total;
  d["skipped"] = s.skipped;
  d["finished"] = s.finished;
  d["successes"] = s.successes;
  d["interrupted"] = s.interrupted;
  d["seconds"] = s.seconds;
  d["steps"] = s.steps;
  d["out"] = out;
  return d;
}

void bind_evaluate(py::module_& m) {
  m.def("evaluate", &datnav::python::evaluate, py::arg("agent"), py::arg("scenes"),
        py::arg("episodes"), py::arg("out"), py::arg("workers") = 1, py::arg("cache") = "",
        py::arg("seed") = 0, py::arg("size") = py::none(), py::arg("render") = true,
        py::arg("max_steps") = py::none(), py::arg("resume") = false, py::arg("progress") = false,
        py::arg("device") = "auto", py::arg("name") = py::none(),
        py::arg("cull_back_faces") = false, py::arg("detector") = py::none(),
        py::arg("sample") = false,
        "Runs an agent (a spec such as \"random\", or a Python agent) through datnav eval's "
        "runner, writing the same result records to out; returns the run summary");
}

}  // namespace datnav::python
