// datnav.Env (internal to the Python module): one environment, its episode
// bookkeeping and its NumPy observations.
#pragma once

#include "core.h"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace datnav::python {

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

py::list shortest_path(PyEnv& py_env, const py::object& target, const py::object& start);

}  // namespace datnav::python
