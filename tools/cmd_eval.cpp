// gen-episodes, eval, metrics and table.
#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "commands.h"
#include "common.h"
#include "datnav/eval/detector_eval.h"
#include "datnav/eval/episodes.h"
#include "datnav/eval/metrics.h"
#include "datnav/eval/runner.h"
#include "datnav/experiments/records.h"
#include "datnav/experiments/tables.h"

namespace datnav::cli {
namespace {

std::atomic<bool> g_interrupted{false};
extern "C" void on_interrupt(int) { g_interrupted = true; }

}  // namespace

Runner add_gen_episodes(CLI::App& app) {
  auto* command = app.add_subcommand(
      "gen-episodes",
      "Generate an episode dataset (gzip JSON, Habitat ObjectNav-like): starts uniform over "
      "reachable "
      "states, a target visible from some reachable state, L* >= 2, stored with each episode");
  auto scenes = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto config = std::make_shared<EpisodeGenConfig>();
  command->add_option("--scenes", *scenes, "Folder of scene folders (each with a scene.json)")
      ->required();
  command
      ->add_option("--split", config->split,
                   "Which scenes: train, val or test (scene.json metadata or floorplan number)")
      ->check(CLI::IsMember({"train", "val", "test"}))
      ->capture_default_str();
  command->add_option("--per-type", config->per_type, "Episodes per room type")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  command->add_option("--seed", config->seed, "Seed (same seed, same file)")->capture_default_str();
  command->add_option("--out", *out, "Output file (.json.gz)")->required();
  return [scenes, out, config]() {
    auto found = discover_scenes(*scenes);
    if (!found) return fail(found.error().message);
    auto episodes = generate_episodes(*found, *config);
    if (!episodes) return fail(episodes.error().message);
    auto written = write_episodes(*episodes, *out, *config);
    if (!written) return fail(written.error().message);
    std::cout << "wrote " << episodes->size() << " " << config->split << " episodes to " << *written
              << "\n";
    return 0;
  };
}

Runner add_eval(CLI::App& app) {
  auto* command = app.add_subcommand("eval",
                                     "Run an agent on an episode file with N worker threads; one "
                                     "JSON line per finished episode, flushed as "
                                     "it finishes. Same seed, same records, whatever --workers is");
  auto config = std::make_shared<RunConfig>();
  auto shard = std::make_shared<std::string>("0/1");
  auto no_render = std::make_shared<bool>(false);
  auto quiet = std::make_shared<bool>(false);
  auto detector = std::make_shared<std::string>("oracle");
  auto* scenes_option =
      command->add_option("--scenes", config->scenes_dir, "Folder of scene folders");
  command
      ->add_option("--cache", config->cache_dir,
                   "State cache (datnav cache) to run on instead of --scenes: same records, "
                   "no physics or rendering; --size must be the cache's")
      ->excludes(scenes_option);
  command->add_option("--episodes", config->episodes_file, "Episode file from gen-episodes")
      ->required();
  command
      ->add_option("--agent", config->agent,
                   "random | oracle | walk (never Done: fixed-length timing runs) | "
                   "dat:CHECKPOINT | torchscript:FILE")
      ->capture_default_str();
  command->add_option("--out", config->out, "Results (.jsonl); must not exist unless --resume")
      ->required();
  command
      ->add_option("--workers", config->workers,
                   "Worker threads, each with its own environment and renderer; each takes "
                   "whole scenes, so a scene is built once (at most one worker per scene)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  command
      ->add_option("--shard", *shard,
                   "i/N: run every N-th episode starting at i (cluster job arrays)")
      ->capture_default_str();
  command->add_flag("--resume", config->resume,
                    "Skip episodes already in --out and append the rest");
  command
      ->add_option("--max-steps", config->max_steps,
                   "Step limit (default: 100, 200 in living rooms)")
      ->check(CLI::Range(1, 100000));
  command->add_option("--seed", config->seed, "Seed of the agent's and the detector's RNG")
      ->capture_default_str();
  command
      ->add_option("--size", config->environment.render_config.width,
                   "Image width and height, pixels")
      ->check(CLI::Range(16, 2048))
      ->capture_default_str();
  command
      ->add_option("--device", config->environment.render_config.egl.device,
                   "EGL device: auto, cpu, N or cuda:N")
      ->capture_default_str();
  add_cull_back_faces_flag(*command, config->environment.render_config.cull_back_faces);
  command->add_flag("--no-render", *no_render,
                    "Do not render (blind agents; the detector-based 'seen' is then -1)");
  command->add_flag("--quiet", *quiet, "No progress bar");
  add_detector_option(*command, *detector);
  add_sample_flag(*command, config->sample);
  return [config, shard, no_render, quiet, command, detector]() {
    if (config->scenes_dir.empty() && config->cache_dir.empty())
      return fail("eval: give --scenes DIR (live) or --cache DIR (a state cache)");
    if (auto spec = apply_detector_option(*detector, config->environment); !spec)
      return fail(spec.error().message);
    auto parsed = parse_shard(*shard);
    if (!parsed) return fail(parsed.error().message);
    config->shard_index = parsed->first;
    config->shard_count = parsed->second;
    config->environment.render_config.set_image_size(config->environment.render_config.width);
    config->follow_agent_image_size = command->count("--size") == 0;
    config->follow_agent_detector = command->count("--detector") == 0;
    config->render = !*no_render;
    if (!*quiet) config->progress = draw_run_progress;
    config->warning = print_run_warning;
    std::signal(SIGINT, on_interrupt);
    std::signal(SIGTERM, on_interrupt);
    auto summary = run_evaluation(*config, &g_interrupted);
    if (!summary) return fail(summary.error().message);
    std::cerr << "finished " << summary->finished << " episodes (" << summary->skipped
              << " already done) in " << summary->seconds << " s, "
              << summary->steps / std::max(summary->seconds, 1e-9) << " steps/s, SR "
              << (summary->finished ? 100.0 * summary->successes / summary->finished : 0.0)
              << "% -> " << config->out << "\n";
    if (summary->interrupted) {
      std::cerr << "datnav: interrupted; every finished episode is in " << config->out
                << ", rerun with --resume\n";
      return 130;
    }
    return 0;
  };
}

Runner add_metrics(CLI::App& app) {
  auto* command = app.add_subcommand("metrics",
                                     "SR, SPL, SNE for ALL and L*>=5, episode length, the "
                                     "search/navigate phase split under both 'seen' "
                                     "definitions, and breakdowns by room type and category, from "
                                     "result files (shards are merged)");
  auto files = std::make_shared<std::vector<std::string>>();
  auto json = std::make_shared<bool>(false);
  auto merge_runs = std::make_shared<bool>(false);
  command->add_option("RESULTS", *files, "results.jsonl files")->required();
  command->add_flag("--json", *json, "Print JSON");
  command->add_flag("--merge-runs", *merge_runs,
                    "Score records of different runs (agents, seeds, episode files or settings) "
                    "together; without it they are refused (shards of one run always combine)");
  return [files, json, merge_runs]() {
    auto records = read_results(*files, *merge_runs);
    if (!records) return fail(records.error().message);
    const Metrics m = compute_metrics(*records);
    std::cout << (*json ? metrics_json(m) + "\n" : metrics_text(m));
    return 0;
  };
}

Runner add_table(CLI::App& app) {
  auto* command = app.add_subcommand(
      "table",
      "A table laid out like the paper's: one row per --run NAME=results.jsonl[,seed2.jsonl...], "
      "mean +- standard deviation over the files (seeds) of each row");
  auto kind = std::make_shared<std::string>("sota");
  auto format = std::make_shared<std::string>("md");
  auto runs = std::make_shared<std::vector<std::string>>();
  command
      ->add_option("--kind", *kind,
                   "sota | ablation | tamsa | structures | robothor | phase | sight (structures "
                   "and robothor end with the mean episode length, as the paper's do; sight: "
                   "what the detector saw, SR after the first sight, the share of successes "
                   "that lost the target after it, and each row minus the first with its "
                   "standard error; memory: the memory figure's rows, SR/SPL/SNE on L >= 5 "
                   "with the memory an agent reads and the training steps/s, from each run's "
                   "runs/RUN/ record)")
      ->check(CLI::IsMember(
          {"sota", "ablation", "tamsa", "structures", "robothor", "phase", "sight", "memory"}))
      ->capture_default_str();
  auto results = std::make_shared<std::vector<std::string>>();
  auto seeds = std::make_shared<int>(3);
  auto sample = std::make_shared<bool>(false);
  auto* run_option = command->add_option("--run", *runs, "NAME=results.jsonl[,more.jsonl]");
  command
      ->add_option("--results", *results,
                   "Instead of --run: a folder of committed records (results/<table>, as "
                   "reproduce --results writes it; repeatable, the first folder holding a "
                   "row's seed wins): the rows of --kind (sight: its learned rows, phase: "
                   "Baseline, DOA, DAT) from FOLDER/VARIANT-seedS.jsonl.gz for S = 1..--seeds; "
                   "a partial table marks what is missing")
      ->excludes(run_option);
  command->add_option("--seeds", *seeds, "With --results: the seeds each row should have")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  command->add_flag("--sample", *sample,
                    "With --results: the records of reproduce --sample (VARIANT-sample-seedS)");
  command->add_option("--format", *format, "md | latex | csv")
      ->check(CLI::IsMember({"md", "latex", "csv"}))
      ->capture_default_str();
  auto seen = std::make_shared<std::string>("detector");
  command
      ->add_option("--seen", *seen,
                   "When the navigate phase starts (SNE, phase split): detector (its first "
                   "sight with confidence > 0.4, the DAT code's rule) or gt (ground-truth "
                   "visibility); the caption names it")
      ->check(CLI::IsMember({"detector", "gt"}))
      ->capture_default_str();
  return [kind, format, runs, seen, results, seeds, sample]() {
    std::vector<TableRun> parsed;
    for (const auto& r : *runs) {
      auto run = parse_table_run(r);
      if (!run) return fail(run.error().message);
      parsed.push_back(*run);
    }
    if (results->empty() && parsed.empty())
      return fail("table: give --run NAME=FILES or --results FOLDER");
    if (!results->empty()) {
      for (const auto& folder : *results)
        if (!std::filesystem::is_directory(folder))
          return fail(folder + ": no such folder (--results)");
      const bool sight = *kind == "sight";
      for (const auto& row : table_rows(sight ? "sota" : *kind)) {
        if (sight && row.variant.empty()) continue;  // the sight table compares learned rows
        TableRun run{row.name, {}, *seeds};
        for (int s = 1; s <= *seeds; ++s) {
          for (const auto& folder : *results) {
            const auto file = std::filesystem::path(folder) /
                              (record_name(row.variant, s, *sample) + ".jsonl.gz");
            if (std::filesystem::is_regular_file(file)) {
              run.files.push_back(file.string());
              break;
            }
          }
        }
        if (sight && run.files.empty()) {
          std::cerr << "table: " << row.name << ": no records; left out\n";
          continue;
        }
        parsed.push_back(run);
      }
    }
    if (*kind == "memory") {
      for (auto& run : parsed) {
        for (const auto& file : run.files) {
          auto facts = run_facts(file);
          if (!facts) return fail(facts.error().message);
          run.memory_bytes = facts->memory_bytes;
          if (facts->steps_per_second >= 0) run.steps_per_second.push_back(facts->steps_per_second);
        }
      }
    }
    auto table = make_table(*kind, parsed, *format, *seen);
    if (!table) return fail(table.error().message);
    std::cout << *table;
    return 0;
  };
}

}  // namespace datnav::cli

namespace datnav::cli {

Runner add_eval_detector(CLI::App& app) {
  auto* command = app.add_subcommand(
      "eval-detector",
      "Score detectors on the same renders of reachable states of one split's scenes: AP@0.5 "
      "per category and its mean, recall by object size (seen at confidence > 0.4 and IoU >= "
      "0.5), false positives per frame, calibration (ECE) and ms per frame (docs/detector.md)");
  auto scenes = std::make_shared<std::string>();
  auto split = std::make_shared<std::string>("val");
  auto specs = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  auto target_set = std::make_shared<std::string>("ai2thor");
  auto c = std::make_shared<DetectorEvalConfig>();
  command->add_option("--scenes", *scenes, "Folder of scene folders")->required();
  command->add_option("--split", *split, "train, val or test")
      ->check(CLI::IsMember({"train", "val", "test"}))
      ->capture_default_str();
  command->add_option("--target-set", *target_set, "ai2thor (rooms) or robothor (apartments)")
      ->capture_default_str();
  command
      ->add_option("--detector", *specs,
                   "A detector to score (repeat): oracle, noisy[:...] or learned:FILE")
      ->required();
  command->add_option("--frames", c->frames, "Renders in all, over the split's scenes")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  command->add_option("--size", c->render_size, "Render side, pixels (the eval default)")
      ->check(CLI::Range(16, 4096))
      ->capture_default_str();
  command->add_option("--seed", c->seed, "Which states are rendered; the noisy detector's key")
      ->capture_default_str();
  command
      ->add_option("--min-pixels", c->min_pixels,
                   "Ignore instances of fewer mask pixels (no positive; a row matching only one "
                   "is neither correct nor false); 1 scores every visible instance")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  command->add_option("--out", *out, "Also write the figures as Markdown to this file");
  return [scenes, split, specs, out, target_set, c]() {
    std::vector<DetectorSpec> parsed;
    for (const auto& s : *specs) {
      auto spec = parse_detector_spec(s);
      if (!spec) return fail(spec.error().message);
      parsed.push_back(*spec);
    }
    if (!find_target_set(*target_set))
      return fail("--target-set: unknown '" + *target_set + "' (expected " + target_set_names() +
                  ")");
    auto found = discover_scenes(*scenes);
    if (!found) return fail(found.error().message);
    std::vector<std::string> paths;
    for (const auto& scene : *found)
      if (scene.split == *split && target_set_of_room_type(scene.room_type).name == *target_set)
        paths.push_back(scene.path);
    if (paths.empty())
      return fail(*scenes + ": no " + *split + "-split scene of the " + *target_set +
                  " target set");
    auto figures = evaluate_detectors(
        paths, parsed, *c, [](const std::string& line) { std::cerr << "  " << line << std::endl; });
    if (!figures) return fail(figures.error().message);
    const std::string table = detection_figures_markdown(*figures);
    std::cout << table;
    if (!out->empty()) {
      std::ofstream file(*out);
      file << "<!-- datnav eval-detector --split " << *split << " --frames " << c->frames
           << " --size " << c->render_size << " --seed " << c->seed << " --min-pixels "
           << c->min_pixels << " -->\n\n"
           << table;
      if (!file) return fail(*out + ": cannot be written");
    }
    return 0;
  };
}

}  // namespace datnav::cli
