#include "core.h"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace datnav::python {

[[noreturn]] void raise(const Error& e) { throw UserError(e.message); }
[[noreturn]] void raise(const std::string& where, const std::string& what) {
  raise(make_error(where, what));
}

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

Expected<std::shared_ptr<const World>> shared_world(const std::string& path,
                                                    const WorldOptions& options) {
  // One share per load option the module exposes (up axis, objects from nodes).
  static std::mutex mutex;
  static std::map<std::pair<int, bool>, std::unique_ptr<WorldShare>> shares;
  WorldShare* share = nullptr;
  {
    std::lock_guard<std::mutex> lock(mutex);
    auto& slot = shares[{static_cast<int>(options.load.up), options.load.objects_from_nodes}];
    if (!slot) slot = std::make_unique<WorldShare>(options);
    share = slot.get();
  }
  return share->open(path);
}

}  // namespace datnav::python
