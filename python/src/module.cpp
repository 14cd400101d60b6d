// The `datnav` Python module (docs/python.md): a thin pybind11 binding over
// datnav_env (Environment, cached environment), datnav_agent (agents) and
// datnav_eval (episodes, runner, metrics). Everything it computes comes from
// those libraries; python/src/ converts between them and NumPy / Python
// objects: core.h (shared pieces), env.cpp (Env), vector_env.cpp (VectorEnv),
// evaluate.cpp (evaluate, Python agents), this file (the module).
//
// Errors: every datnav Error becomes datnav.Error (a ValueError) carrying the
// message the CLI prints; nothing here lets a C++ exception or a bad input end
// the interpreter.

#include "env.h"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace datnav::python {

PyObject* g_error_type = nullptr;  // datnav.Error

namespace {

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

  bind_env(m);

  bind_vector_env(m);

  m.def("shortest_path", &datnav::python::shortest_path, py::arg("env"), py::arg("target"),
        py::arg("start") = py::none(),
        "Action indices of a shortest path from the env's state (or start=) to a state where "
        "target is visible, ending with Done (5); its length is L*");
  m.def("metrics", &datnav::python::metrics, py::arg("records"), py::arg("merge_runs") = false,
        "datnav metrics --json of result files (a path or a list of paths) or of record dicts");
  bind_evaluate(m);
}
