// datnav.VectorEnv: N environments stepped together on persistent threads.
#include "core.h"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace datnav::python {

namespace {

// N persistent threads running one job at a time; job(worker) for every worker.
// One worker runs the job on the calling thread (no hand-off cost).
class WorkerPool {
 public:
  explicit WorkerPool(int workers) : count_(workers) {
    if (workers == 1) return;
    for (int w = 0; w < workers; ++w) threads_.emplace_back([this, w] { loop(w); });
  }
  ~WorkerPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
    }
    wake_.notify_all();
    for (auto& t : threads_) t.join();
  }
  int size() const { return count_; }
  // Runs job on every worker and waits; the first UserError is rethrown here.
  void run(const std::function<void(int)>& job) {
    if (threads_.empty()) return job(0);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      job_ = &job;
      pending_ = size();
      error_.reset();
      ++generation_;
    }
    wake_.notify_all();
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [&] { return pending_ == 0; });
    job_ = nullptr;
    if (error_) throw UserError(*error_);
  }

 private:
  void loop(int w) {
    std::uint64_t seen = 0;
    while (true) {
      const std::function<void(int)>* job;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return quit_ || generation_ != seen; });
        if (quit_) return;
        seen = generation_;
        job = job_;
      }
      std::optional<std::string> error;
      try {
        (*job)(w);
      } catch (const std::exception& e) {
        error = e.what();
      }
      std::lock_guard<std::mutex> lock(mutex_);
      if (error && !error_) error_ = error;
      if (--pending_ == 0) done_.notify_all();
    }
  }

  int count_ = 1;
  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void(int)>* job_ = nullptr;
  std::uint64_t generation_ = 0;
  int pending_ = 0;
  bool quit_ = false;
  std::optional<std::string> error_;
};

class PyVectorEnv {
 public:
  ~PyVectorEnv() { close(); }  // each environment is destroyed on its own thread
  PyVectorEnv(std::vector<EnvSpec> specs, int workers) {
    if (specs.empty()) raise("datnav.VectorEnv", "needs at least one environment spec");
    if (workers < 1 || workers > 256) raise("workers", "must be in 1..256");
    const int n = static_cast<int>(specs.size());
    workers = std::min(workers, n);
    bool renders = false;
    for (const EnvSpec& spec : specs) renders = renders || spec.render;
    if (renders) size_software_rasteriser(workers);  // before the first renderer
    py::gil_scoped_release release;
    pool_ = std::make_unique<WorkerPool>(workers);
    cores_.resize(n);
    // Environment b lives on worker b % workers (its GL context stays on that thread).
    pool_->run([&](int w) {
      for (int b = w; b < n; b += pool_->size()) cores_[b] = std::make_unique<EnvCore>(specs[b]);
    });
  }

  int size() const { return static_cast<int>(cores_.size()); }
  void check_open() const {
    if (!pool_) raise("datnav.VectorEnv", "the environment is closed");
  }

  py::tuple reset() {
    check_open();
    {
      py::gil_scoped_release release;
      for_each([&](int b) { cores_[b]->reset_random(); });
    }
    layout_ = ObsLayout::of(cores_[0]->observation());
    for (int b = 1; b < size(); ++b) {
      if (!(ObsLayout::of(cores_[b]->observation()) == layout_))
        raise("datnav.VectorEnv", "environment " + std::to_string(b) + " (" +
                                      cores_[b]->spec().path +
                                      ") gives observations of another shape than environment 0");
    }
    ObsArrays obs(layout_, size());
    const auto p = obs.pointers();
    {
      py::gil_scoped_release release;
      for_each([&](int b) { write_observation(cores_[b]->observation(), layout_, p, b); });
    }
    started_ = true;
    return py::make_tuple(obs.to_dict(), infos(nullptr));
  }

  // Steps every environment; one that ends is reset at once (auto-reset), and
  // its slot holds the first observation of its next episode.
  py::tuple step(const py::object& actions_object) {
    check_open();
    if (!started_) raise("datnav.VectorEnv.step", "call reset() first");
    std::vector<Action> actions;
    const py::ssize_t count = py::len(actions_object);
    if (count != size())
      raise("datnav.VectorEnv.step",
            "expected " + std::to_string(size()) + " actions, got " + std::to_string(count));
    if (py::isinstance<py::array>(actions_object) &&
        py::reinterpret_borrow<py::array>(actions_object).dtype().kind() == 'i') {
      // An integer array (the usual case): read directly, no Python objects.
      auto values = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(
          actions_object);
      if (values.ndim() != 1)
        raise("datnav.VectorEnv.step", "expected a 1-D array of " + std::to_string(size()) +
                                           " actions, got " + std::to_string(values.ndim()) +
                                           " dimensions");
      for (py::ssize_t b = 0; b < count; ++b) {
        const std::int64_t a = values.at(b);
        if (a < 0 || a >= kNumActions)
          raise("action " + std::to_string(a), "out of range; expected 0..5 (MoveAhead .. Done)");
        actions.push_back(static_cast<Action>(a));
      }
    } else {
      for (auto a : actions_object) actions.push_back(parse_action_object(a));
    }
    ObsArrays obs(layout_, size());
    py::array_t<float> rewards(size());
    py::array_t<bool> terminated(size()), truncated(size());
    const auto p = obs.pointers();
    float* r = rewards.mutable_data();
    bool* te = terminated.mutable_data();
    bool* tr = truncated.mutable_data();
    std::vector<StepTruth> truth(size());
    std::vector<int> lengths(size());
    {
      py::gil_scoped_release release;
      for_each([&](int b) {
        EnvCore& c = *cores_[b];
        c.step(actions[b]);
        r[b] = c.reward();
        te[b] = c.terminated();
        tr[b] = c.truncated();
        truth[b] = c.env().truth();
        lengths[b] = c.steps();
        if (c.over()) c.reset_random();
        write_observation(c.observation(), layout_, p, b);
      });
    }
    py::dict info = infos(&truth);
    py::array_t<std::int64_t> length(size());
    for (int b = 0; b < size(); ++b) length.mutable_data()[b] = lengths[b];
    info["episode_step"] = length;
    return py::make_tuple(obs.to_dict(), rewards, terminated, truncated, info);
  }

  void close() {
    py::gil_scoped_release release;
    if (!pool_) return;
    for_each([&](int b) { cores_[b].reset(); });
    pool_.reset();
  }

 private:
  void for_each(const std::function<void(int)>& f) {
    const int n = size();
    pool_->run([&](int w) {
      for (int b = w; b < n; b += pool_->size()) f(b);
    });
  }

  py::dict infos(const std::vector<StepTruth>* truth) {
    const int n = size();
    py::array_t<bool> visible(n), sees(n), collided(n), success(n);
    for (int b = 0; b < n; ++b) {
      const StepTruth t = truth ? (*truth)[b] : cores_[b]->env().truth();
      visible.mutable_data()[b] = t.target_visible;
      sees.mutable_data()[b] = t.detector_sees;
      collided.mutable_data()[b] = t.collided;
      success.mutable_data()[b] = step_succeeded(t);
    }
    py::dict d;
    d["target_visible"] = visible;
    d["detector_sees"] = sees;
    d["collided"] = collided;
    d["success"] = success;
    return d;
  }

  std::unique_ptr<WorkerPool> pool_;
  std::vector<std::unique_ptr<EnvCore>> cores_;
  ObsLayout layout_;
  bool started_ = false;
};

}  // namespace

void bind_vector_env(py::module_& m) {
  py::class_<PyVectorEnv>(m, "VectorEnv")
      .def(py::init([](const py::list& specs, int workers, int size, bool render, bool depth,
                       bool instance, std::uint64_t seed, const py::object& max_steps,
                       const std::string& device, bool cull_back_faces,
                       const std::string& detector) {
             std::vector<EnvSpec> parsed;
             int index = 0;
             for (auto item : specs) {
               EnvSpec s = env_spec("", size, render, depth, instance, seed + index, max_steps,
                                    device, "y", false);
               s.cull_back_faces = cull_back_faces;
               s.detector = detector;
               if (py::isinstance<py::str>(item)) {
                 s.path = item.cast<std::string>();
               } else {
                 auto d = item.cast<py::dict>();
                 for (auto [key, value] : d) {
                   const std::string k = key.cast<std::string>();
                   if (k == "scene_or_cache" || k == "path") {
                     s.path = value.cast<std::string>();
                   } else if (k == "size") {
                     s.size = value.cast<int>();
                   } else if (k == "render") {
                     s.render = value.cast<bool>();
                   } else if (k == "depth") {
                     s.depth = value.cast<bool>();
                   } else if (k == "instance") {
                     s.instance = value.cast<bool>();
                   } else if (k == "seed") {
                     s.seed = value.cast<std::uint64_t>();
                   } else if (k == "max_steps") {
                     s.max_steps = value.is_none() ? 0 : value.cast<int>();
                   } else if (k == "device") {
                     s.device = value.cast<std::string>();
                   } else if (k == "up") {
                     s.up = value.cast<std::string>();
                   } else if (k == "objects_from_nodes") {
                     s.objects_from_nodes = value.cast<bool>();
                   } else if (k == "cull_back_faces") {
                     s.cull_back_faces = value.cast<bool>();
                   } else if (k == "detector") {
                     s.detector = value.cast<std::string>();
                   } else {
                     raise("specs[" + std::to_string(index) + "]",
                           "unknown key \"" + k +
                               "\" (scene_or_cache, size, render, depth, instance, seed, "
                               "max_steps, device, up, objects_from_nodes, cull_back_faces, "
                               "detector)");
                   }
                 }
                 if (s.path.empty())
                   raise("specs[" + std::to_string(index) + "]", "needs scene_or_cache");
               }
               parsed.push_back(std::move(s));
               ++index;
             }
             return new PyVectorEnv(std::move(parsed), workers);
           }),
           py::arg("specs"), py::arg("workers") = 1, py::arg("size") = 300,
           py::arg("render") = true, py::arg("depth") = false, py::arg("instance") = false,
           py::arg("seed") = 0, py::arg("max_steps") = py::none(), py::arg("device") = "auto",
           py::arg("cull_back_faces") = false, py::arg("detector") = "oracle")
      .def("reset", &PyVectorEnv::reset)
      .def("step", &PyVectorEnv::step, py::arg("actions"))
      .def("close", &PyVectorEnv::close)
      .def_property_readonly("num_envs", &PyVectorEnv::size)
      .def("__len__", &PyVectorEnv::size)
      .def("__enter__", [](PyVectorEnv& e) -> PyVectorEnv& { return e; })
      .def("__exit__", [](PyVectorEnv& e, py::args) { e.close(); });
}

}  // namespace datnav::python
