#include "common.h"

#include <cstdio>
#include <iostream>

#include "commands.h"

namespace datnav::cli {

int fail(const std::string& message) {
  std::cerr << "datnav: " << message << "\n";
  return 1;
}

void add_scene_args(CLI::App& command, SceneArgs& args) {
  command
      .add_option("SCENE", args.path,
                  "Scene folder, scene.json, or a bare mesh file (GLB, OBJ, PLY, FBX, ...)")
      ->required();
  command.add_option("--up", args.up, "Up axis of a bare mesh file (scene.json declares its own)")
      ->check(CLI::IsMember({"y", "z"}))
      ->capture_default_str();
  command
      .add_option("--unit-scale", args.unit_scale,
                  "Metres per unit of a bare mesh file (0.01 for cm)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command.add_option(
      "--start", args.start,
      "Flood-fill start x,z in metres (default: the scene's agent_start, else the largest region)");
}

Expected<WorldOptions> world_options(const SceneArgs& args) {
  WorldOptions options;
  options.load.up = args.up == "z" ? UpAxis::Z : UpAxis::Y;
  options.load.unit_scale = args.unit_scale;
  if (!args.start.empty()) {
    float x, z;
    char tail;
    if (std::sscanf(args.start.c_str(), "%f,%f%c", &x, &z, &tail) != 2) {
      return make_error("--start \"" + args.start + "\"", "expected x,z in metres");
    }
    options.start = Eigen::Vector2f(x, z);
  }
  return options;
}

}  // namespace datnav::cli
