// reproduce: the flags of `datnav reproduce` into a ReproduceConfig, the
// table's defaults (RoboTHOR's apartments and detector), then
// run_reproduction() (datnav/experiments/reproduce.h), which plans and runs it.
#include <memory>
#include <string>

#include "commands.h"
#include "common.h"
#include "datnav/experiments/reproduce.h"
#include "datnav/render/detector.h"

namespace datnav::cli {

Runner add_reproduce(CLI::App& app) {
  auto* command = app.add_subcommand(
      "reproduce",
      "Reproduce one of the paper's tables end to end: the scene library, val and test "
      "episodes, the state cache with image features, every row trained for every seed "
      "(checkpoint chosen on the full val split, never on test), evaluation on test, and the "
      "table (md, LaTeX, CSV: mean +- std over seeds) with a manifest of every command. "
      "Rerunning the command skips finished work and resumes the rest; Ctrl-C stops cleanly");
  auto args = std::make_shared<ReproduceConfig>();
  command
      ->add_option("--table", args->table,
                   "sota | ablation | tamsa | structures | phase | robothor (the supplementary "
                   "RoboTHOR table: Random, Baseline and DAT on apartments, floorplans 1-89 "
                   "unless --types/--floorplans say otherwise) | memory (the memory figure: "
                   "TOMG, object and image features stored for L = 10, 20, 27, 40; variants "
                   "memory-FEATURE-L, TOMG L = 27 is dat; `datnav plot memory` draws it)")
      ->check(
          CLI::IsMember({"sota", "ablation", "tamsa", "structures", "phase", "robothor", "memory"}))
      ->capture_default_str();
  command->add_option("--seeds", args->seeds, "Training seeds per row (1..N)")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  command
      ->add_option("--budget", args->budget,
                   "quick: cpu preset, sized for a 2-core machine (docs/dat.md gives the times); "
                   "paper: the paper preset and a long run, for a GPU")
      ->check(CLI::IsMember({"quick", "paper"}))
      ->capture_default_str();
  command
      ->add_option("--protocol", args->protocol,
                   "paper: only the rows with Pretrain get imitation (the paper's table); "
                   "equal-start: every row gets the same imitation warm start first")
      ->check(CLI::IsMember({"paper", "equal-start"}))
      ->capture_default_str();
  command->add_option("--out", args->out, "Output folder (created; rerun to resume)")->required();
  command->add_option("--scenes", args->scenes,
                      "An existing scene library to use instead of generating OUT/scenes");
  command->add_option("--types", args->types, "Room types of a generated library")
      ->capture_default_str();
  command->add_option("--floorplans", args->floorplans, "Floorplans of a generated library")
      ->capture_default_str();
  command->add_option("--pack", args->pack, "Asset pack of a generated library: auto|sh3d|builtin")
      ->check(CLI::IsMember({"auto", "sh3d", "builtin"}))
      ->capture_default_str();
  command->add_option("--per-type", args->per_type, "Val and test episodes per room type")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  command->add_option("--jobs", args->jobs, "Parallel scenes when caching, eval workers")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  add_detector_option(*command, args->detector);
  add_sample_flag(*command, args->sample);
  command->add_option("--size", args->size, "Image side, pixels (cache, training and test)")
      ->check(CLI::Range(16, 2048))
      ->capture_default_str();
  command
      ->add_option("--parallel", args->parallel,
                   "Rows x seeds trained and tested at once (each training uses one core)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  command->add_option("--rows", args->rows, "Only these rows (names or variants, comma separated)");
  command->add_option("--add-rows", args->add_rows,
                      "DAT variants to train and test beside the table's rows, comma separated "
                      "(e.g. dat-spatial: DAT with the image's 7 x 7 layout kept, as the authors' "
                      "code keeps it; docs/dat.md); each is a row named after it");
  command
      ->add_option("--imitation-updates", args->imitation_updates,
                   "Override the budget's imitation updates")
      ->check(CLI::Range(0, 100000000));
  command->add_option("--updates", args->updates, "Override the budget's RL updates")
      ->check(CLI::Range(0, 100000000));
  command->add_option("--envs", args->envs, "Override the budget's environments")
      ->check(CLI::Range(1, 256));
  command->add_option("--rollout", args->rollout, "Override the budget's rollout length")
      ->check(CLI::Range(1, 10000));
  command->add_option("--val-every", args->val_every, "Override the budget's validation interval")
      ->check(CLI::Range(1, 100000000));
  command->add_flag("--dry-run", args->dry_run, "Print the plan (every command) and stop");
  auto* prepare = command->add_flag(
      "--prepare-only", args->prepare_only,
      "Run only the stages every row shares (scenes, episodes, cache) and stop: the first job "
      "of a cluster run (datnav submit reproduce)");
  command
      ->add_option("--shard", args->shard,
                   "i/N: train and test only the rows x seeds whose index % N == i, once "
                   "--prepare-only has run (one Slurm array task each); the same command "
                   "without --shard then writes the tables")
      ->excludes(prepare);
  command
      ->add_option(
          "--results", args->results,
          "A folder of committed records (results/<table>; repeatable): every row x seed whose "
          "records there match its configuration (library, episodes, cache, train and test "
          "commands, model code version) is taken from there instead of run, a run whose "
          "configuration changed runs again, and each run that finishes here is written into "
          "the first folder (records, key, training log) as soon as it finishes, with the test "
          "episodes and the manifest; commit that folder")
      ->excludes(prepare)
      ->excludes("--shard");

  return [args, command]() -> int {
    if (args->table == "robothor") {  // RoboTHOR's apartments: 60 train, 15 val, 14 test
      if (command->count("--types") == 0) args->types = "apartment";
      if (command->count("--floorplans") == 0) args->floorplans = "1-89";
      if (command->count("--detector") == 0) {  // apartments see RoboTHOR's 13 targets
        const std::string spec = std::string("learned:builtin:") + kShippedRobothorDetector;
        if (auto shipped = parse_detector_spec(spec); !shipped)
          return fail("reproduce --table robothor: " + shipped.error().message +
                      "; pass --detector");
        args->detector = spec;
      }
    }
    return run_reproduction(*args);
  };
}

}  // namespace datnav::cli
