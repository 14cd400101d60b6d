#include "common.h"

#include <cstdio>
#include <iostream>

#include "commands.h"

namespace datnav::cli {

int fail(const std::string& message) {
  std::cerr << "datnav: " << message << "\n";
  return 1;
}

void add_cull_back_faces_flag(CLI::App& command, bool& cull_back_faces) {
  command.add_flag(
      "--cull-back-faces", cull_back_faces,
      "Cull the back faces of closed surfaces the camera is outside of: 10-50 % faster frames on "
      "llvmpipe; about 1 pixel in 10^5 differs (silhouette pixels a back face won by rounding), "
      "which changed 1 or 2 of 200 learned-agent records (docs/rendering.md)");
}

void add_detector_option(CLI::App& command, std::string& spec) {
  command
      .add_option("--detector", spec,
                  "Where the detector rows come from: oracle (exact boxes from the instance "
                  "mask), noisy[:miss=M,jitter=J,conf=C,fp=F] (the mask rule with misses, box "
                  "jitter, confidence noise and false positives; plain noisy: miss=0.2, "
                  "jitter=0.1, conf=0.1, fp=0.02), learned (the shipped network, "
                  "models/detector-cpu.pt) or learned:FILE (a network from datnav "
                  "train-detector; its appearance embedding fills DAT's appearance values). A "
                  "DAT checkpoint records its detector: eval and video run it with that one "
                  "when --detector is not given, and refuse another (docs/detector.md)")
      ->capture_default_str();
}

Expected<DetectorSpec> apply_detector_option(const std::string& spec, EnvironmentConfig& config) {
  auto parsed = parse_detector_spec(spec);
  if (!parsed) return parsed.error();
  apply_detector_spec(*parsed, config);
  return parsed;
}

void add_sample_flag(CLI::App& command, bool& sample) {
  command.add_flag("--sample", sample,
                   "Learned agents sample each action from the policy (keyed by seed, episode "
                   "and step) instead of taking its argmax, the default and the authors' test "
                   "protocol");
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
  command.add_option("--start", args.start,
                     "Flood-fill start x,z in metres (default: the scene's agent_start, else the "
                     "largest indoor region of the lowest level; scene-info lists every region "
                     "with a start)");
  command.add_flag("--objects-from-nodes", args.objects_from_nodes,
                   "Bare mesh files: nodes named after a category (Chair, Fridge.001, "
                   "IfcFurnishingElement Sofa, ...) become scene objects");
}

Expected<WorldOptions> world_options(const SceneArgs& args) {
  WorldOptions options;
  options.load.up = args.up == "z" ? UpAxis::Z : UpAxis::Y;
  options.load.unit_scale = args.unit_scale;
  options.load.objects_from_nodes = args.objects_from_nodes;
  if (args.objects_from_nodes && is_scene_description(args.path)) {
    return make_error("--objects-from-nodes",
                      "is for bare mesh files; " + args.path +
                          " is a scene folder or scene.json, which lists its own objects");
  }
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
