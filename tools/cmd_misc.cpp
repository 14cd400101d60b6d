// make-scene and version.
#include <iostream>

#include "commands.h"
#include "datnav/scenes/primitive_room.h"
#ifdef DATNAV_HAVE_TORCH
#include "datnav/dat/config.h"
#include "datnav/dat/model.h"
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

#ifdef DATNAV_HAVE_TORCH
Runner add_dat_init(CLI::App& app) {
  auto* command = app.add_subcommand("dat-init",
                                     "Write an untrained DAT checkpoint (a preset and a table "
                                     "variant) for `eval --agent dat:FILE`: a random-weights "
                                     "reference; `datnav train` trains one, `datnav "
                                     "reproduce` trains every row of a table");
  auto preset = std::make_shared<std::string>("cpu");
  auto variant = std::make_shared<std::string>();
  auto seed = std::make_shared<std::uint64_t>(0);
  auto out = std::make_shared<std::string>();
  command->add_option("--preset", *preset, "paper | cpu")
      ->check(CLI::IsMember({"paper", "cpu"}))
      ->capture_default_str();
  command->add_option("--variant", *variant,
                      "A table row, e.g. ablation-1 .. ablation-9, tamsa-a5 (default: full DAT)");
  command->add_option("--seed", *seed, "Initialisation seed")->capture_default_str();
  command->add_option("--out", *out, "Checkpoint file")->required();
  return [preset, variant, seed, out]() {
    auto config =
        variant->empty() ? dat::preset_config(*preset) : dat::variant_config(*preset, *variant);
    if (!config) return fail(config.error().message);
    auto model = dat::DatModel::create(*config, *seed);
    if (!model) return fail(model.error().message);
    auto saved = model->save(*out);
    if (!saved) return fail(saved.error().message);
    std::cout << "wrote " << *out << "\n";
    return 0;
  };
}
#endif

Runner add_version(CLI::App& app) {
  app.add_subcommand("version", "Print the datnav version and the libraries it was built with");
  return []() {
    std::cout << "datnav " << DATNAV_VERSION << "\n";
#ifdef DATNAV_HAVE_TORCH
    std::cout << dat::torch_build_info() << "\n";
    std::cout << "BLAS: " << dat::blas_info() << "\n";
    std::cout << "Batched products: " << dat::batched_products_info() << "\n";
#else
    std::cout << "built without LibTorch (DATNAV_WITH_TORCH=OFF)\n";
#endif
    return 0;
  };
}

}  // namespace datnav::cli
