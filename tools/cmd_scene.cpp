// scene-info and path: what a scene holds and how to reach a category.
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "common.h"

namespace datnav::cli {
namespace {

nlohmann::json box_json(const Eigen::AlignedBox3f& b) {
  return {{"min", {b.min().x(), b.min().y(), b.min().z()}},
          {"max", {b.max().x(), b.max().y(), b.max().z()}}};
}

// Whether the world's navigation graph is this region (it holds the region's seed cell).
bool in_use(const World& world, const FloorRegion& region) {
  const int p = world.graph.position_index(region.seed.ix, region.seed.iz);
  return p >= 0 && std::abs(world.graph.position(p).floor_y - region.seed.floor_y) <=
                       world.protocol.body.step_height;
}

void print_regions(const World& world, const FloorSurvey& survey) {
  std::cout << "\nfloor regions (" << survey.regions.size()
            << "; the first is the default, --start x,z picks another)\n";
  std::cout << "  " << std::right << std::setw(3) << "#" << std::setw(10) << "area m2"
            << std::setw(9) << "level m" << std::setw(9) << "indoor" << std::setw(8) << "cells"
            << "  " << std::left << std::setw(14) << "start x,z"
            << "note\n";
  int small = 0;
  for (std::size_t i = 0; i < survey.regions.size(); ++i) {
    const FloorRegion& r = survey.regions[i];
    // Regions under 1 m^2 (cells boxed in under a table, ledges) are counted,
    // not listed, unless in use; --json lists them all.
    if (r.area_m2 < 1.0 && !in_use(world, r)) {
      ++small;
      continue;
    }
    std::string start = "-";
    if (r.start) {
      char text[48];
      std::snprintf(text, sizeof text, "%.2f,%.2f", r.start->x(), r.start->y());
      start = text;
    }
    std::string note = in_use(world, r) ? "in use" : "";
    if (r.upper) note += std::string(note.empty() ? "" : ", ") + "upper level";
    if (!r.start)
      note += std::string(note.empty() ? "" : ", ") + "over a lower surface: no --start";
    std::cout << "  " << std::right << std::setw(3) << i + 1 << std::setw(10) << r.area_m2
              << std::setw(9) << r.level_y << std::setw(9) << (r.indoor ? "yes" : "no")
              << std::setw(8) << r.cells << "  " << std::left << std::setw(14) << start << note
              << "\n";
  }
  if (small > 0)
    std::cout << "  and " << small << " region" << (small == 1 ? "" : "s")
              << " under 1 m2 (--json lists every region)\n";
}

void print_summary(const SceneSummary& s) {
  std::cout << std::fixed << std::setprecision(2);
  std::cout << "scene      " << s.name << "  (" << s.source << ")\n";
  if (!s.room_type.empty()) std::cout << "room type  " << s.room_type << "\n";
  std::cout << "targets    " << s.target_set << " (" << s.target_count << " categories)\n";
  const Eigen::Vector3f size = s.bounds.sizes();
  std::cout << "bounds     x " << s.bounds.min().x() << ".." << s.bounds.max().x() << "  y "
            << s.bounds.min().y() << ".." << s.bounds.max().y() << "  z " << s.bounds.min().z()
            << ".." << s.bounds.max().z() << "  (" << size.x() << " x " << size.y() << " x "
            << size.z() << " m)\n";
  std::cout << "triangles  " << s.triangles << "\n";
  std::cout << "objects    " << s.objects << "\n";
  std::cout << "reachable  " << s.positions << " positions, " << s.states << " states\n";
  if (!s.categories.empty()) {
    std::cout << "\n  " << std::left << std::setw(16) << "category" << std::right << std::setw(10)
              << "instances" << std::setw(15) << "seen from"
              << "  target\n";
    for (const auto& c : s.categories) {
      std::cout << "  " << std::left << std::setw(16) << c.category << std::right << std::setw(10)
                << c.instances << std::setw(9) << c.states_seeing << " states"
                << (c.is_target ? "  yes" : "") << "\n";
    }
  }
  for (const auto& t : s.missing_targets)
    std::cout << "warning: target " << t << " of this room type is missing\n";
}

}  // namespace

Runner add_scene_info(CLI::App& app) {
  auto* command = app.add_subcommand(
      "scene-info",
      "Objects by category, bounds, triangle count, reachable positions and states, per "
      "category the number of reachable states from which an instance is visible, and every "
      "floor region (area, level, indoor or outdoor, a start for --start)");
  auto args = std::make_shared<SceneArgs>();
  auto json = std::make_shared<bool>(false);
  add_scene_args(*command, *args);
  command->add_flag("--json", *json, "Print JSON instead of a table");
  return [args, json]() {
    auto options = world_options(*args);
    if (!options) return fail(options.error().message);
    // Nothing here renders: texture images are not decoded (the codec module
    // and its OpenCV libraries stay unloaded; every figure is the same).
    options->load.decode_textures = false;
    auto world = open_world(args->path, *options);
    if (!world) return fail(world.error().message);
    const SceneSummary s = summarize(**world);
    auto survey = survey_floor((*world)->physics, (*world)->protocol);
    if (!survey) return fail((*world)->scene->source + ": " + survey.error().message);
    if (!*json) {
      print_summary(s);
      print_regions(**world, *survey);
      return 0;
    }
    nlohmann::json j = {{"name", s.name},
                        {"source", s.source},
                        {"room_type", s.room_type},
                        {"target_set", s.target_set},
                        {"triangles", s.triangles},
                        {"bounds", box_json(s.bounds)},
                        {"objects", s.objects},
                        {"reachable_positions", s.positions},
                        {"reachable_states", s.states},
                        {"missing_targets", s.missing_targets}};
    j["categories"] = nlohmann::json::array();
    for (const auto& c : s.categories) {
      j["categories"].push_back({{"category", c.category},
                                 {"target", c.is_target},
                                 {"instances", c.instances},
                                 {"states_seeing", c.states_seeing},
                                 {"visible", c.states_seeing > 0}});
    }
    j["regions"] = nlohmann::json::array();
    for (const FloorRegion& r : survey->regions) {
      j["regions"].push_back(
          {{"area_m2", r.area_m2},
           {"cells", r.cells},
           {"level_y", r.level_y},
           {"indoor", r.indoor},
           {"covered_fraction", r.covered},
           {"upper_level", r.upper},
           {"start", r.start ? nlohmann::json{r.start->x(), r.start->y()} : nlohmann::json()},
           {"in_use", in_use(**world, r)}});
    }
    std::cout << j.dump(2) << "\n";
    return 0;
  };
}

Runner add_path(CLI::App& app) {
  auto* command = app.add_subcommand(
      "path",
      "Shortest action sequence from a pose to a state where an instance of CATEGORY is visible: "
      "the actions, L* (Done included) and the geodesic length in metres");
  auto args = std::make_shared<SceneArgs>();
  auto from = std::make_shared<std::string>();
  auto to = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  add_scene_args(*command, *args);
  command->add_option(
      "--from", *from,
      "Start pose x,z,rotation,horizon (m, m, degrees, degrees); default: the scene's agent_start "
      "facing +z, level");
  command->add_option("--to", *to, "Target category, e.g. Television")->required();
  command->add_flag("--json", *json, "Print JSON");
  return [args, from, to, json]() {
    auto options = world_options(*args);
    if (!options) return fail(options.error().message);
    auto world = open_world(args->path, *options);
    if (!world) return fail(world.error().message);
    std::string from_text = *from;
    if (from_text.empty()) {
      const auto& start = (*world)->scene->agent_start;
      if (!start)
        return fail((*world)->scene->source +
                    ": has no agent_start; give --from x,z,rotation,horizon");
      const float g = (*world)->protocol.grid_size;
      char text[64];
      std::snprintf(text, sizeof text, "%.4f,%.4f,0,%d", std::round(start->x() / g) * g,
                    std::round(start->y() / g) * g, (*world)->protocol.horizon_min_deg);
      from_text = text;
    }
    auto start = parse_pose(**world, from_text);
    if (!start) return fail(start.error().message);
    auto path = path_to_category(**world, *start, *to);
    if (!path) return fail(path.error().message);
    const ProtocolConfig& c = (*world)->protocol;
    const AgentPose goal = (*world)->graph.pose(path->goal_state);
    if (*json) {
      nlohmann::json actions = nlohmann::json::array();
      for (Action a : path->actions) actions.push_back(std::string(action_name(a)));
      std::cout << nlohmann::json{{"from", state_key(*start, c)},
                                  {"to", *to},
                                  {"actions", actions},
                                  {"optimal_actions", path->optimal_actions},
                                  {"length_m", path->length_m},
                                  {"goal", state_key(goal, c)}}
                       .dump(2)
                << "\n";
      return 0;
    }
    std::cout << "from    " << state_key(*start, c) << "\nto      " << *to << " (visible from "
              << state_key(goal, c) << ")\nactions";
    for (Action a : path->actions) std::cout << " " << action_name(a);
    std::cout << "\nL*      " << path->optimal_actions << " actions (Done included)\nlength  "
              << std::fixed << std::setprecision(3) << path->length_m << " m\n";
    return 0;
  };
}

}  // namespace datnav::cli
