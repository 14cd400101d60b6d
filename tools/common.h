// Options shared by the commands that open a scene.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "datnav/env/environment.h"
#include "datnav/nav/world.h"

namespace datnav::cli {

struct SceneArgs {
  std::string path;
  std::string up = "y";
  float unit_scale = 1.0f;
  std::string start;  // "x,z"
  bool objects_from_nodes = false;
};

// Adds SCENE plus --up, --unit-scale, --start and --objects-from-nodes to a subcommand.
void add_scene_args(CLI::App& command, SceneArgs& args);
// Turns them into WorldOptions; fails on a malformed --start and on
// --objects-from-nodes with a scene folder or scene.json.
Expected<WorldOptions> world_options(const SceneArgs& args);

// Adds --cull-back-faces (RenderConfig::cull_back_faces, off by default) to a
// subcommand that renders, with its measured effect in the help.
void add_cull_back_faces_flag(CLI::App& command, bool& cull_back_faces);

// Adds --detector SPEC (detector.h: oracle | noisy[:...] | learned:FILE) to a
// subcommand whose runs see detector rows; `spec` keeps the text.
void add_detector_option(CLI::App& command, std::string& spec);
// Parses `spec` (one-line error naming --detector) into `config`'s detector.
Expected<DetectorSpec> apply_detector_option(const std::string& spec, EnvironmentConfig& config);
// Adds --sample (learned agents sample their actions instead of the argmax).
void add_sample_flag(CLI::App& command, bool& sample);

}  // namespace datnav::cli
