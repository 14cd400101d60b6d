#include "env.h"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace datnav::python {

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

void bind_env(py::module_& m) {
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
}

}  // namespace datnav::python
