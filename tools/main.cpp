// datnav: benchmark harness for embodied object navigation.
#include <iostream>
#include <map>

#include "commands.h"
#include "datnav/base/heap.h"
#ifdef DATNAV_HAVE_TORCH
#include "datnav/dat/dat_agent.h"
#include "datnav/dat/learned_detector.h"
#include "datnav/dat/torchscript_agent.h"
#endif

namespace {

int run(int argc, char** argv) {
  datnav::keep_freed_memory();  // datnav/base/heap.h: no page faults per frame or step
  CLI::App app{
      "datnav: a Bullet + assimp + EGL benchmark harness for embodied object navigation.\n"
      "Run 'datnav COMMAND --help' for the options of a command."};
  app.require_subcommand(1);
#ifdef DATNAV_HAVE_TORCH
  datnav::register_agent_factory(
      "dat", datnav::AgentFactoryWithOptions(
                 [](const std::string& checkpoint, const datnav::AgentOptions& options) {
                   return datnav::dat::make_dat_agent(
                       checkpoint, {.greedy = !options.sample, .image_encoder = ""});
                 }));
  datnav::register_pixel_detector_factory(
      [](const std::string& file, const datnav::TargetSet& targets) {
        return datnav::dat::make_learned_detector(file, targets);
      });
  datnav::register_agent_factory("torchscript", [](const std::string& file) {
    return datnav::dat::make_torchscript_agent(file);
  });
#endif
  std::map<CLI::App*, datnav::cli::Runner> runners;
  auto add = [&](datnav::cli::Runner (*adder)(CLI::App&)) {
    const std::size_t before = app.get_subcommands({}).size();
    datnav::cli::Runner runner = adder(app);
    runners[app.get_subcommands({})[before]] = std::move(runner);
  };
  add(datnav::cli::add_scene_info);
  add(datnav::cli::add_path);
  add(datnav::cli::add_make_scene);
  add(datnav::cli::add_gen_episodes);
  add(datnav::cli::add_eval);
  add(datnav::cli::add_eval_detector);
  add(datnav::cli::add_metrics);
  add(datnav::cli::add_table);
  add(datnav::cli::add_cache);
  add(datnav::cli::add_export_offline);
  add(datnav::cli::add_show);
  add(datnav::cli::add_video);
  add(datnav::cli::add_plot);
  add(datnav::cli::add_report);
#ifdef DATNAV_HAVE_TORCH
  datnav::cli::enable_submit_reproduce(datnav::cli::add_reproduce);
#endif
  add(datnav::cli::add_submit);
  add(datnav::cli::add_version);
#ifdef DATNAV_HAVE_TORCH
  add(datnav::cli::add_dat_init);
  add(datnav::cli::add_train_encoder);
  add(datnav::cli::add_train_detector);
  add(datnav::cli::add_train);
  add(datnav::cli::add_reproduce);
#endif
#ifdef DATNAV_HAVE_RENDER_COMMANDS
  add(datnav::cli::add_render);
  add(datnav::cli::add_topdown);
  add(datnav::cli::add_egl_info);
#endif
#ifdef DATNAV_HAVE_SCENE_COMMANDS
  add(datnav::cli::add_gen_scenes);
  add(datnav::cli::add_scene_stats);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  for (auto& [command, runner] : runners) {
    if (command->parsed()) return runner();
  }
  return 1;
}
}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    // Bad input never gets here (commands return messages); this is a bug.
    std::cerr << "datnav: internal error: " << e.what() << "\n";
    return 2;
  } catch (...) {
    std::cerr << "datnav: internal error\n";
    return 2;
  }
}
