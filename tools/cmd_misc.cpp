// make-scene and version.
#include <iostream>

#include "commands.h"
#include "datnav/scenes/primitive_room.h"
#ifdef DATNAV_HAVE_TORCH
#include "datnav/dat/torch_info.h"
#endif

namespace datnav::cli {

Runner add_make_scene(CLI::App& app) {
  auto* command = app.add_subcommand(
      "make-scene",
      "Write the built-in default scene (a furnished 6 x 6 m living room of primitive boxes) as a "
      "scene folder: scene.json plus GLB meshes exported through assimp");
  auto out = std::make_shared<std::string>();
  auto config = std::make_shared<scenes::PrimitiveRoomConfig>();
  command->add_option("--out", *out, "Output folder")->required();
  command->add_option("--width", config->width, "Interior size along x, m")
      ->check(CLI::Range(2.0f, 20.0f))
      ->capture_default_str();
  command->add_option("--depth", config->depth, "Interior size along z, m")
      ->check(CLI::Range(2.0f, 20.0f))
      ->capture_default_str();
  return [out, config]() {
    const auto written = scenes::write_scene_folder(scenes::make_primitive_room(*config), *out);
    if (!written) return fail(written.error().message);
    std::cout << "wrote " << *written << "\n";
    return 0;
  };
}

Runner add_version(CLI::App& app) {
  app.add_subcommand("version", "Print the datnav version and the libraries it was built with");
  return []() {
    std::cout << "datnav " << DATNAV_VERSION << "\n";
#ifdef DATNAV_HAVE_TORCH
    std::cout << dat::torch_build_info() << "\n";
#else
    std::cout << "built without LibTorch (DATNAV_WITH_TORCH=OFF)\n";
#endif
    return 0;
  };
}

}  // namespace datnav::cli
