// Internal to the datnav Python module (python/src/): the pieces its Env,
// VectorEnv, evaluate() and module files share. Errors: every datnav Error
// becomes datnav.Error (a ValueError) carrying the message the CLI prints;
// nothing here lets a C++ exception or a bad input end the interpreter.
#pragma once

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

// datnav.Error: bad user input, with the CLI's message.
struct UserError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
extern PyObject* g_error_type;  // datnav.Error (module.cpp)

[[noreturn]] void raise(const Error& e);
[[noreturn]] void raise(const std::string& where, const std::string& what);

template <class T>
T unwrap(Expected<T> x) {
  if (!x) raise(x.error());
  return std::move(x).value();
}

// The training protocol's reward (sim/task.h: +5 on a successful Done, -0.01
// a step, +0.01 for a MoveAhead that moved).
inline const TaskReward kReward;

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
AgentPose grid_start(const Episode& e, const ProtocolConfig& protocol);

bool is_cache_dir(const std::string& path);

// An integer (int, NumPy integer: anything with __index__), else datnav.Error.
long index_value(const py::handle& value, const std::string& what, const std::string& expected);

Action parse_action_object(const py::handle& action);

// A target of the environment's target set, by name or row.
int parse_target(const py::handle& target, const TargetSet& set);

// The World of a scene, shared by every Env and VectorEnv slot of this
// process open on it with the same options (its collision queries are
// thread-safe).
Expected<std::shared_ptr<const World>> shared_world(const std::string& path,
                                                    const WorldOptions& options);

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
    config.render_config.set_image_size(spec_.size);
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
      env_ = unwrap(open_live_environment(unwrap(shared_world(spec_.path, options)), config));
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

inline constexpr int kDetectionColumns = 5;  // confidence, x0, y0, x1, y1 (pixels)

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
                       int b);

py::dict step_info(EnvCore& core);

AgentPose parse_start(EnvironmentInterface& env, const py::handle& start, int& state);

std::string episode_repr(const Episode& e);

EnvSpec env_spec(const std::string& path, int size, bool render, bool depth, bool instance,
                 std::uint64_t seed, const py::object& max_steps, const std::string& device,
                 const std::string& up, bool objects_from_nodes);

// The module is bound in this order (module.cpp): constants, Episode and
// datnav.episodes, Env (env.cpp), VectorEnv (vector_env.cpp), shortest_path,
// metrics, evaluate (evaluate.cpp).
void bind_env(py::module_& m);
void bind_vector_env(py::module_& m);
void bind_evaluate(py::module_& m);
Expected<std::unique_ptr<Agent>> make_python_agent(const std::string&);

}  // namespace datnav::python
