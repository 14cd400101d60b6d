// The `datnav` Python module (docs/python.md): a thin pybind11 binding over
// datnav_sim (Environment, cached environment), datnav_agent (agents) and
// datnav_eval (episodes, runner, metrics). Everything it computes comes from
// those libraries; this file converts between them and NumPy / Python objects.
//
// Errors: every datnav Error becomes datnav.Error (a ValueError) carrying the
// message the CLI prints; nothing here lets a C++ exception or a bad input end
// the interpreter.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "datnav/agent/agent.h"
#include "datnav/base/categories.h"
#include "datnav/base/file_io.h"
#include "datnav/base/heap.h"
#include "datnav/env/cached_environment.h"
#include "datnav/env/environment.h"
#include "datnav/env/planning.h"
#include "datnav/env/task.h"
#include "datnav/eval/episodes.h"
#include "datnav/eval/metrics.h"
#include "datnav/eval/runner.h"
#include "datnav/nav/world.h"
#include "datnav/render/egl_context.h"
#ifdef DATNAV_PYTHON_HAVE_TORCH
#include "datnav/dat/dat_agent.h"
#include "datnav/dat/learned_detector.h"
#endif

namespace py = pybind11;
namespace fs = std::filesystem;

namespace datnav::python {
namespace {

// datnav.Error: bad user input, with the CLI's message.
struct UserError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
PyObject* g_error_type = nullptr;  // datnav.Error

[[noreturn]] void raise(const Error& e) { throw UserError(e.message); }
[[noreturn]] void raise(const std::string& where, const std::string& what) {
  raise(make_error(where, what));
}

template <class T>
T unwrap(Expected<T> x) {
  if (!x) raise(x.error());
  return std::move(x).value();
}

// The training protocol's reward (sim/task.h: +5 on a successful Done, -0.01
// a step, +0.01 for a MoveAhead that moved).
const TaskReward kReward;

// What one Env is opened with (the Python constructor's arguments).
struct EnvSpec {
  std::string path;  // scene folder, scene.json, bare mesh, or CACHE/SCENE folder
  int size = 300;    // square images, pixels
  bool render = true;
  bool depth = false;
  bool instance = false;
  std::uint64_t seed = 0;
  int max_steps = 0;  // 0: the protocol's limit (100; 200 in living rooms)
  std::string device = "auto";
  std::string up = "y";             // bare meshes only
  bool objects_from_nodes = false;  // bare meshes only: SceneLoadOptions::objects_from_nodes
  bool cull_back_faces = false;     // RenderConfig::cull_back_faces
  std::string detector = "oracle";  // DetectorSpec text (detector.h)
};

// An episode's grid start (its file stores metres; validate_against() does the same).
AgentPose grid_start(const Episode& e, const ProtocolConfig& protocol) {
  AgentPose pose = e.start;
  pose.ix = static_cast<int>(std::lround(e.start_x / protocol.grid_size));
  pose.iz = static_cast<int>(std::lround(e.start_z / protocol.grid_size));
  return pose;
}

bool is_cache_dir(const std::string& path) {
  std::error_code ec;
  return fs::is_directory(path, ec) && fs::exists(fs::path(path) / "cache.json", ec);
}

// An integer (int, NumPy integer: anything with __index__), else datnav.Error.
long index_value(const py::handle& value, const std::string& what, const std::string& expected) {
  auto index = py::reinterpret_steal<py::object>(PyNumber_Index(value.ptr()));
  if (index) {
    int overflow = 0;
    const long v = PyLong_AsLongAndOverflow(index.ptr(), &overflow);
    if (!overflow && !(v == -1 && PyErr_Occurred())) return v;
  }
  PyErr_Clear();
  raise(what + " " + std::string(py::str(py::repr(value))), expected);
}

Action parse_action_object(const py::handle& action) {
  if (py::isinstance<py::str>(action)) {
    const std::string name = action.cast<std::string>();
    if (auto a = parse_action(name)) return *a;
    raise("action \"" + name + "\"",
          "unknown action; expected 0..5 or MoveAhead, RotateLeft, RotateRight, LookUp, "
          "LookDown, Done");
  }
  const long value =
      index_value(action, "action", "expected an action index 0..5 or an action name");
  if (value < 0 || value >= kNumActions)
    raise("action " + std::to_string(value),
          "out of range; expected 0..5 (" + std::string(action_name(Action::MoveAhead)) + " .. " +
              std::string(action_name(Action::Done)) + ")");
  return static_cast<Action>(value);
}

// A target of the environment's target set, by name or row.
int parse_target(const py::handle& target, const TargetSet& set) {
  const std::string last = std::to_string(set.size() - 1);
  if (py::isinstance<py::str>(target)) {
    const std::string name = target.cast<std::string>();
    if (auto t = set.index(name)) return *t;
    const std::string guess = suggest_category(name);
    raise("target \"" + name + "\"",
          "not one of the " + std::to_string(set.size()) + " categories of the " +
              std::string(set.name) + " target set" +
              (guess.empty() || !set.contains(guess) ? "" : " (did you mean " + guess + "?)"));
  }
  const long value = index_value(target, "target", "expected a category name or index 0.." + last);
  if (value < 0 || value >= set.size())
    raise("target " + std::to_string(value),
          "out of range; expected 0.." + last + " or a category name");
  return static_cast<int>(value);
}

// One environment and its episode bookkeeping (limit, reward, termination),
// shared by Env and VectorEnv. Not thread-safe; VectorEnv gives each to one thread.
class EnvCore {
 public:
  explicit EnvCore(EnvSpec spec) : spec_(std::move(spec)) {
    if (spec_.size < 16 || spec_.size > 2048) raise("size", "must be in 16..2048 pixels");
    if (spec_.max_steps < 0) raise("max_steps", "must be positive");
    EnvironmentConfig config;
    config.render = spec_.render;
    config.depth = spec_.depth;
    config.instance_to_agent = spec_.instance;
    config.render_config.width = config.render_config.height = spec_.size;
    config.render_config.egl.device = spec_.device;
    config.render_config.cull_back_faces = spec_.cull_back_faces;
    config.detector.seed = spec_.seed;
    apply_detector_spec(unwrap(parse_detector_spec(spec_.detector)), config);
    if (is_cache_dir(spec_.path)) {
      env_ = unwrap(open_cached_environment(spec_.path, config));
    } else {
      WorldOptions options;
      if (spec_.up == "z") {
        options.load.up = UpAxis::Z;
      } else if (spec_.up != "y") {
        raise("up \"" + spec_.up + "\"", "expected y or z");
      }
      options.load.objects_from_nodes = spec_.objects_from_nodes;
      env_ = unwrap(open_live_environment(spec_.path, options, config));
    }
  }

  const EnvSpec& spec() const { return spec_; }
  EnvironmentInterface& env() { return *env_; }
  const Observation& observation() const { return *obs_; }
  bool started() const { return obs_ != nullptr; }
  int limit() const {
    if (spec_.max_steps > 0) return spec_.max_steps;
    return evaluation_step_limit(room_);  // 100; 200 in living rooms, 300 in apartments
  }

  // Starts an episode at a reachable state towards a target category.
  void reset_to(int state, int target, std::uint64_t frame_key, std::string episode_id,
                std::string room_type) {
    room_ = room_type.empty() ? env_->room_type() : std::move(room_type);
    episode_id_ = std::move(episode_id);
    target_ = target;
    obs_ = &env_->reset(env_->state_pose(state), target, frame_key);
    steps_ = 0;
    reward_ = 0;
    terminated_ = truncated_ = false;
    ++resets_;
  }

  // A start uniform over the states from which the target is reachable but not
  // yet visible, towards a target of the room type visible from somewhere;
  // keyed by (seed, reset count), so the same seed gives the same episodes.
  void reset_random() {
    if (candidates_.empty()) {
      const TargetSet& set = env_->target_set();
      std::vector<int> pool;
      for (auto name : targets_of_room_type(env_->room_type())) {
        if (auto t = set.index(name)) pool.push_back(*t);
      }
      if (pool.empty()) {
        for (int c = 0; c < set.size(); ++c) pool.push_back(c);
      }
      for (int c : pool) {
        const auto& goal = env_->goal_states(std::string(set[c]));
        std::vector<int> distance = distances_to_goal(*env_, goal);
        std::vector<int> starts;
        for (int s = 0; s < static_cast<int>(distance.size()); ++s)
          if (distance[s] > 0) starts.push_back(s);
        if (!starts.empty()) candidates_.emplace_back(c, std::move(starts));
      }
      if (candidates_.empty())
        raise(spec_.path,
              "no target category is visible from any reachable state; pass start= and target=");
    }
    const std::uint64_t n = resets_;
    const auto& [target, starts] =
        candidates_[keyed_random(spec_.seed, "datnav.python.target", n) % candidates_.size()];
    const int state = starts[keyed_random(spec_.seed, "datnav.python.start", n) % starts.size()];
    reset_to(state, target, keyed_random(spec_.seed, "datnav.python.frame", n),
             "reset-" + std::to_string(n), "");
  }

  // One action; sets reward / terminated / truncated. Never throws.
  void step(Action action) {
    obs_ = &env_->step(action);
    ++steps_;
    const StepTruth& truth = env_->truth();
    reward_ = step_reward(kReward, action, truth);
    terminated_ = truth.done;
    truncated_ = !terminated_ && steps_ >= limit();
  }

  float reward() const { return reward_; }
  bool terminated() const { return terminated_; }
  bool truncated() const { return truncated_; }
  bool over() const { return terminated_ || truncated_; }
  int steps() const { return steps_; }
  const std::string& episode_id() const { return episode_id_; }
  int target() const { return target_; }

 private:
  EnvSpec spec_;
  std::unique_ptr<EnvironmentInterface> env_;
  const Observation* obs_ = nullptr;
  std::string room_, episode_id_;
  int target_ = -1;
  int steps_ = 0;
  float reward_ = 0;
  bool terminated_ = false, truncated_ = false;
  std::uint64_t resets_ = 0;
  std::vector<std::pair<int, std::vector<int>>> candidates_;  // (target, start states)
};

// Which arrays an observation has (fixed for an environment after its first reset).
struct ObsLayout {
  bool rgb = false, depth = false, instance = false, features = false;
  int width = 0, height = 0, feature_count = 0;
  int rows = 0;        // detector rows: the size of the scene's target set
  int appearance = 0;  // appearance values per row (learned detectors; 0: none)

  static ObsLayout of(const Observation& o) {
    ObsLayout l;
    l.rows = static_cast<int>(o.detections.size());
    l.rgb = o.rgb != nullptr;
    l.depth = o.depth != nullptr;
    l.instance = o.instance != nullptr;
    l.features = o.features != nullptr;
    l.width = o.width;
    l.height = o.height;
    l.feature_count = o.feature_count;
    l.appearance = o.appearance_dim;
    return l;
  }
  bool operator==(const ObsLayout&) const = default;
};

constexpr int kDetectionColumns = 5;  // confidence, x0, y0, x1, y1 (pixels)

// Arrays of a batch of B observations (B = 0: a single one, no batch axis).
struct ObsArrays {
  std::optional<py::array_t<std::uint8_t>> rgb;
  std::optional<py::array_t<float>> depth;
  std::optional<py::array_t<std::int32_t>> instance;
  std::optional<py::array_t<float>> features;
  std::optional<py::array_t<float>> appearance;
  py::array_t<float> detections, pose;
  py::array_t<std::int64_t> target, step;
  py::array_t<bool> last_action_success;

  static std::vector<py::ssize_t> shape(int batch, std::vector<py::ssize_t> tail) {
    if (batch > 0) tail.insert(tail.begin(), batch);
    return tail;
  }
  ObsArrays(const ObsLayout& l, int batch)
      : detections(shape(batch, {l.rows, kDetectionColumns})),
        pose(shape(batch, {4})),
        target(shape(batch, {})),
        step(shape(batch, {})),
        last_action_success(shape(batch, {})) {
    if (l.rgb) rgb.emplace(shape(batch, {l.height, l.width, 3}));
    if (l.depth) depth.emplace(shape(batch, {l.height, l.width}));
    if (l.instance) instance.emplace(shape(batch, {l.height, l.width}));
    if (l.features) features.emplace(shape(batch, {l.feature_count}));
    if (l.appearance > 0) appearance.emplace(shape(batch, {l.rows, l.appearance}));
  }

  // Raw pointers, so that worker threads fill the arrays without the GIL.
  struct Pointers {
    std::uint8_t* rgb = nullptr;
    float* depth = nullptr;
    std::int32_t* instance = nullptr;
    float* features = nullptr;
    float* appearance = nullptr;
    float* detections = nullptr;
    float* pose = nullptr;
    std::int64_t* target = nullptr;
    std::int64_t* step = nullptr;
    bool* last_action_success = nullptr;
  };
  Pointers pointers() {
    Pointers p;
    if (rgb) p.rgb = rgb->mutable_data();
    if (depth) p.depth = depth->mutable_data();
    if (instance) p.instance = instance->mutable_data();
    if (features) p.features = features->mutable_data();
    if (appearance) p.appearance = appearance->mutable_data();
    p.detections = detections.mutable_data();
    p.pose = pose.mutable_data();
    p.target = target.mutable_data();
    p.step = step.mutable_data();
    p.last_action_success = last_action_success.mutable_data();
    return p;
  }

  py::dict to_dict() const {
    py::dict d;
    if (rgb) d["rgb"] = *rgb;
    if (depth) d["depth"] = *depth;
    if (instance) d["instance"] = *instance;
    if (features) d["features"] = *features;
    if (appearance) d["appearance"] = *appearance;
    d["detections"] = detections;
    d["pose"] = pose;
    d["target"] = target;
    d["step"] = step;
    d["last_action_success"] = last_action_success;
    return d;
  }
};

// Copies observation `o` into slot `b` of the arrays (no GIL needed).
void write_observation(const Observation& o, const ObsLayout& l, const ObsArrays::Pointers& p,
                       int b) {
  const std::size_t pixels = std::size_t(l.width) * l.height;
  if (p.rgb && o.rgb) std::memcpy(p.rgb + b * pixels * 3, o.rgb->data(), pixels * 3);
  if (p.depth && o.depth)
    std::memcpy(p.depth + b * pixels, o.depth->data(), pixels * sizeof(float));
  if (p.instance && o.instance)
    std::memcpy(p.instance + b * pixels, o.instance->data(), pixels * sizeof(std::int32_t));
  if (p.features && o.features)
    std::memcpy(p.features + std::size_t(b) * l.feature_count, o.features,
                std::size_t(l.feature_count) * sizeof(float));
  if (p.appearance && o.appearance.size() == std::size_t(l.rows) * l.appearance)
    std::memcpy(p.appearance + std::size_t(b) * l.rows * l.appearance, o.appearance.data(),
                o.appearance.size() * sizeof(float));
  float* det = p.detections + std::size_t(b) * l.rows * kDetectionColumns;
  for (int c = 0; c < l.rows && c < static_cast<int>(o.detections.size()); ++c) {
    const Detection& d = o.detections[c];
    det[c * kDetectionColumns + 0] = d.confidence;
    for (int k = 0; k < 4; ++k) det[c * kDetectionColumns + 1 + k] = d.box[k];
  }
  float* pose = p.pose + std::size_t(b) * 4;
  pose[0] = o.pose.x;
  pose[1] = o.pose.z;
  pose[2] = static_cast<float>(o.pose.rotation);
  pose[3] = static_cast<float>(o.pose.horizon);
  p.target[b] = o.target;
  p.step[b] = o.step;
  p.last_action_success[b] = o.last_action_success;
}

py::dict step_info(EnvCore& core) {
  EnvironmentInterface& env = core.env();
  const StepTruth& t = env.truth();
  py::dict info;
  info["target_visible"] = t.target_visible;
  info["detector_sees"] = t.detector_sees;
  info["collided"] = t.collided;
  info["action_success"] = t.success_action;
  info["done"] = t.done;
  info["success"] = step_succeeded(t);
  info["state"] = state_key(env.pose(), env.protocol());
  info["state_index"] = env.state();
  info["step"] = core.steps();
  info["episode_id"] = core.episode_id();
  info["target_name"] = std::string(env.target_set()[core.target()]);
  return info;
}

AgentPose parse_start(EnvironmentInterface& env, const py::handle& start, int& state) {
  AgentPose pose;
  const ProtocolConfig& p = env.protocol();
  std::string text;
  double x = 0, z = 0, rotation = 0, horizon = 0;
  if (py::isinstance<py::str>(start)) {
    text = start.cast<std::string>();
    char tail;
    if (std::sscanf(text.c_str(), "%lf|%lf|%lf|%lf%c", &x, &z, &rotation, &horizon, &tail) != 4)
      raise("start \"" + text + "\"", "expected a state key x|z|rotation|horizon");
  } else {
    auto values = start.cast<std::vector<double>>();
    if (values.size() != 4) raise("start", "expected (x, z, rotation, horizon) in m and degrees");
    x = values[0];
    z = values[1];
    rotation = values[2];
    horizon = values[3];
    text = py::str(py::repr(start));
  }
  pose.ix = static_cast<int>(std::lround(x / p.grid_size));
  pose.iz = static_cast<int>(std::lround(z / p.grid_size));
  pose.rotation = ((static_cast<int>(std::lround(rotation)) % 360) + 360) % 360;
  pose.horizon = static_cast<int>(std::lround(horizon));
  state = env.state_index(pose);
  if (state < 0)
    raise("start " + text, "not a reachable state of " + env.scene_name() + " (grid " +
                               std::to_string(p.grid_size) + " m)");
  return env.state_pose(state);
}

// ---------------------------------------------------------------- Env

class PyEnv {
 public:
  PyEnv(EnvSpec spec, bool copy) : copy_(copy) {
    py::gil_scoped_release release;
    core_ = std::make_unique<EnvCore>(std::move(spec));
  }

  EnvCore& core() {
    if (!core_) raise("datnav.Env", "the environment is closed");
    return *core_;
  }

  py::tuple reset(const py::object& episode, const py::object& start, const py::object& target) {
    EnvCore& c = core();
    if (!episode.is_none()) {
      if (!start.is_none() || !target.is_none())
        raise("reset", "give either episode= or start= and target=, not both");
      if (!py::isinstance<Episode>(episode))
        raise("reset", "episode= takes a datnav.Episode (from datnav.episodes.load)");
      const auto& e = episode.cast<const Episode&>();
      const AgentPose start_pose = grid_start(e, c.env().protocol());
      const int state = c.env().state_index(start_pose);
      if (state < 0)
        raise("episode " + e.episode_id, "its start " + state_key(start_pose, c.env().protocol()) +
                                             " is not a reachable state of " +
                                             c.env().scene_name());
      const auto t = c.env().target_set().index(e.object_category);
      if (!t)
        raise("episode " + e.episode_id,
              "its target " + e.object_category + " is not in " + c.env().scene_name() + "'s " +
                  std::string(c.env().target_set().name) + " target set");
      py::gil_scoped_release release;
      c.reset_to(state, *t, episode_frame_key(c.spec().seed, e.episode_id), e.episode_id,
                 e.room_type);
    } else if (!start.is_none() || !target.is_none()) {
      if (start.is_none() || target.is_none())
        raise("reset", "start= and target= go together (or give episode=, or neither)");
      int state = -1;
      parse_start(c.env(), start, state);
      const int t = parse_target(target, c.env().target_set());
      const std::uint64_t key = keyed_random(c.spec().seed, "datnav.python.frame.start", resets_);
      py::gil_scoped_release release;
      c.reset_to(state, t, key, "start-" + std::to_string(resets_), "");
    } else {
      py::gil_scoped_release release;
      c.reset_random();
    }
    ++resets_;
    layout_ = ObsLayout::of(c.observation());
    return py::make_tuple(observation(), step_info(c));
  }

  py::tuple step(const py::object& action) {
    EnvCore& c = core();
    const Action a = parse_action_object(action);
    if (!c.started()) raise("datnav.Env.step", "call reset() first");
    if (c.over())
      raise("datnav.Env.step", std::string("the episode is over (") +
                                   (c.terminated() ? "Done" : "step limit") +
                                   "); call reset() to start another");
    {
      py::gil_scoped_release release;
      c.step(a);
    }
    return py::make_tuple(observation(), c.reward(), c.terminated(), c.truncated(), step_info(c));
  }

  py::dict observation() {
    EnvCore& c = core();
    const Observation& o = c.observation();
    ObsLayout l = layout_;
    if (!copy_) l.rgb = l.depth = l.instance = false;  // views below
    ObsArrays arrays(l, 0);
    write_observation(o, l, arrays.pointers(), 0);
    py::dict d = arrays.to_dict();
    if (!copy_) {
      // Read-only views into the environment's buffers, valid until the next
      // step() or reset() (the arrays keep this Env alive).
      py::object self = py::cast(this, py::return_value_policy::reference);
      auto view = [&](auto* data, std::vector<py::ssize_t> shape) {
        using T = std::remove_const_t<std::remove_pointer_t<decltype(data)>>;
        py::array_t<T> a(shape, data, self);
        py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
        return a;
      };
      if (o.rgb) d["rgb"] = view(o.rgb->data(), {o.height, o.width, 3});
      if (o.depth) d["depth"] = view(o.depth->data(), {o.height, o.width});
      if (o.instance) d["instance"] = view(o.instance->data(), {o.height, o.width});
    }
    return d;
  }

  void close() {
    py::gil_scoped_release release;
    core_.reset();
  }
  bool closed() const { return !core_; }

 private:
  std::unique_ptr<EnvCore> core_;
  bool copy_ = true;
  ObsLayout layout_;
  std::uint64_t resets_ = 0;
};

// ---------------------------------------------------------------- VectorEnv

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

// ---------------------------------------------------------------- evaluate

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
  config.max_steps = max_steps.is_none() ? 0 : max_steps.cast<int>();
  config.environment.render_config.egl.device = device;
  config.environment.render_config.cull_back_faces = cull_back_faces;
  config.follow_agent_image_size = size.is_none();
  config.environment.render_config.width = config.environment.render_config.height =
      size.is_none() ? 300 : size.cast<int>();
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

// ---------------------------------------------------------------- others

py::list shortest_path(PyEnv& py_env, const py::object& target, const py::object& start) {
  EnvironmentInterface& env = py_env.core().env();
  const int t = parse_target(target, env.target_set());
  int state = -1;
  if (!start.is_none()) {
    parse_start(env, start, state);
  } else {
    if (!py_env.core().started()) raise("shortest_path", "give start= or reset() the env first");
    state = env.state();
  }
  const std::string category(env.target_set()[t]);
  std::vector<int> distance;
  {
    py::gil_scoped_release release;
    distance = distances_to_goal(env, env.goal_states(category));
  }
  if (distance[state] < 0)
    raise(env.scene_name(),
          category + " cannot be reached from " + state_key(env.state_pose(state), env.protocol()));
  py::list actions;
  for (const Action a : shortest_path_actions(env, distance, state))
    actions.append(static_cast<int>(a));
  return actions;
}

py::object metrics(const py::object& records, bool merge_runs) {
  std::vector<EpisodeRecord> parsed;
  if (py::isinstance<py::str>(records)) {
    parsed = unwrap(read_results({records.cast<std::string>()}, merge_runs));
  } else {
    std::vector<std::string> files;
    py::object dumps = py::module_::import("json").attr("dumps");
    int index = 0;
    for (auto item : records) {
      ++index;
      if (py::isinstance<py::str>(item)) {
        files.push_back(item.cast<std::string>());
      } else {
        const std::string line = dumps(item).cast<std::string>();
        parsed.push_back(
            unwrap(record_from_json_line(line, "records[" + std::to_string(index - 1) + "]")));
      }
    }
    if (!files.empty()) {
      if (!parsed.empty()) raise("metrics", "give result files or records, not both");
      parsed = unwrap(read_results(files, merge_runs));
    }
  }
  return py::module_::import("json").attr("loads")(metrics_json(compute_metrics(parsed)));
}

std::string episode_repr(const Episode& e) {
  return "Episode(" + e.episode_id + ", " + e.scene_id + ", " + e.object_category + ", start " +
         state_key(grid_start(e, ProtocolConfig{}), ProtocolConfig{}) + ")";
}

EnvSpec env_spec(const std::string& path, int size, bool render, bool depth, bool instance,
                 std::uint64_t seed, const py::object& max_steps, const std::string& device,
                 const std::string& up, bool objects_from_nodes) {
  EnvSpec s;
  s.path = path;
  s.size = size;
  s.render = render;
  s.depth = depth;
  s.instance = instance;
  s.seed = seed;
  s.max_steps = max_steps.is_none() ? 0 : max_steps.cast<int>();
  if (!max_steps.is_none() && s.max_steps < 1) raise("max_steps", "must be positive");
  s.device = device;
  s.up = up;
  s.objects_from_nodes = objects_from_nodes;
  return s;
}

}  // namespace
}  // namespace datnav::python

PYBIND11_MODULE(datnav, m) {
  using namespace datnav;
  using namespace datnav::python;
  keep_freed_memory();  // as the CLI does (datnav/base/heap.h)
  register_agent_factory("python", make_python_agent);
#ifdef DATNAV_PYTHON_HAVE_TORCH
  // As the CLI registers them (tools/main.cpp): DAT checkpoints and learned detectors.
  register_agent_factory(
      "dat",
      AgentFactoryWithOptions([](const std::string& checkpoint, const AgentOptions& options) {
        return dat::make_dat_agent(checkpoint, {.greedy = !options.sample, .image_encoder = ""});
      }));
  register_pixel_detector_factory(dat::make_learned_detector);
#endif

  m.doc() = "datnav: object navigation benchmark (Gym-style environments, the runner, metrics)";
  static py::exception<UserError> error(m, "Error", PyExc_ValueError);
  g_error_type = error.ptr();
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const UserError& e) {
      PyErr_SetString(g_error_type, e.what());
    }
  });

  py::list actions, categories;
  for (Action a : kAllActions) actions.append(std::string(action_name(a)));
  for (auto c : target_categories()) categories.append(std::string(c));
  py::dict sets;
  for (const TargetSet* set : target_sets()) {
    py::list names;
    for (auto c : set->categories) names.append(std::string(c));
    sets[py::str(std::string(set->name))] = names;
  }
  m.attr("ACTIONS") = actions;
  m.attr("CATEGORIES") = categories;
  m.attr("TARGET_SETS") = sets;
  m.attr("REWARD_SUCCESS") = kReward.success;
  m.attr("REWARD_STEP") = kReward.step;
  m.attr("REWARD_MOVE") = kReward.move;
  m.def("keyed_random", &keyed_random, py::arg("seed"), py::arg("key"), py::arg("counter"),
        "datnav's counter-based RNG (SplitMix64 keyed by seed, text and counter): the numbers the "
        "built-in random agent draws");

  py::class_<Episode>(m, "Episode")
      .def_readonly("episode_id", &Episode::episode_id)
      .def_readonly("scene_id", &Episode::scene_id)
      .def_readonly("room_type", &Episode::room_type)
      .def_readonly("object_category", &Episode::object_category)
      .def_readonly("optimal_actions", &Episode::optimal_actions)
      .def_readonly("geodesic_distance", &Episode::geodesic_distance)
      .def_property_readonly("start",
                             [](const Episode& e) {
                               const ProtocolConfig protocol;  // the benchmark's grid
                               return state_key(grid_start(e, protocol), protocol);
                             })
      .def("__repr__", &episode_repr);
  auto episodes = m.def_submodule("episodes", "Episode files (gzip JSON, gen-episodes)");
  py::module_::import("sys").attr("modules")["datnav.episodes"] =
      episodes;  // import datnav.episodes
  episodes.def(
      "load", [](const std::string& path) { return unwrap(read_episodes(path)); }, py::arg("path"),
      "Reads and validates an episode file; datnav.Error naming it when bad");

  py::class_<PyEnv>(m, "Env")
      .def(py::init([](const std::string& path, int size, bool render, bool depth, bool instance,
                       std::uint64_t seed, const py::object& max_steps, const std::string& device,
                       const std::string& up, bool copy, bool objects_from_nodes,
                       bool cull_back_faces, const std::string& detector) {
             EnvSpec spec = env_spec(path, size, render, depth, instance, seed, max_steps, device,
                                     up, objects_from_nodes);
             spec.cull_back_faces = cull_back_faces;
             spec.detector = detector;
             return new PyEnv(std::move(spec), copy);
           }),
           py::arg("scene_or_cache"), py::arg("size") = 300, py::arg("render") = true,
           py::arg("depth") = false, py::arg("instance") = false, py::arg("seed") = 0,
           py::arg("max_steps") = py::none(), py::arg("device") = "auto", py::arg("up") = "y",
           py::arg("copy") = true, py::arg("objects_from_nodes") = false,
           py::arg("cull_back_faces") = false, py::arg("detector") = "oracle")
      .def("reset", &PyEnv::reset, py::arg("episode") = py::none(), py::arg("start") = py::none(),
           py::arg("target") = py::none())
      .def("step", &PyEnv::step, py::arg("action"))
      .def("close", &PyEnv::close)
      .def_property_readonly("closed", &PyEnv::closed)
      .def_property_readonly("scene_name", [](PyEnv& e) { return e.core().env().scene_name(); })
      .def_property_readonly("room_type", [](PyEnv& e) { return e.core().env().room_type(); })
      .def_property_readonly(
          "target_set", [](PyEnv& e) { return std::string(e.core().env().target_set().name); },
          "Name of the scene's target set: 'ai2thor' (22 rows) or 'robothor' (13)")
      .def_property_readonly(
          "categories",
          [](PyEnv& e) {
            py::list names;
            for (auto c : e.core().env().target_set().categories) names.append(std::string(c));
            return names;
          },
          "The target set's categories in row order (detections rows, target indices)")
      .def_property_readonly("state_count", [](PyEnv& e) { return e.core().env().state_count(); })
      .def_property_readonly("max_steps", [](PyEnv& e) { return e.core().limit(); })
      .def_property_readonly("state",
                             [](PyEnv& e) {
                               EnvironmentInterface& env = e.core().env();
                               return state_key(env.pose(), env.protocol());
                             })
      .def(
          "state_key",
          [](PyEnv& e, int s) {
            EnvironmentInterface& env = e.core().env();
            if (s < 0 || s >= env.state_count())
              raise("state " + std::to_string(s), "out of range");
            return state_key(env.state_pose(s), env.protocol());
          },
          py::arg("state"))
      .def(
          "goal_states",
          [](PyEnv& e, const py::object& target) {
            const TargetSet& set = e.core().env().target_set();
            const std::string c(set[parse_target(target, set)]);
            const auto& goal = e.core().env().goal_states(c);
            return py::array_t<std::uint8_t>(static_cast<py::ssize_t>(goal.size()), goal.data());
          },
          py::arg("target"))
      .def("__enter__", [](PyEnv& e) -> PyEnv& { return e; })
      .def("__exit__", [](PyEnv& e, py::args) { e.close(); });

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

  m.def("shortest_path", &datnav::python::shortest_path, py::arg("env"), py::arg("target"),
        py::arg("start") = py::none(),
        "Action indices of a shortest path from the env's state (or start=) to a state where "
        "target is visible, ending with Done (5); its length is L*");
  m.def("metrics", &datnav::python::metrics, py::arg("records"), py::arg("merge_runs") = false,
        "datnav metrics --json of result files (a path or a list of paths) or of record dicts");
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
