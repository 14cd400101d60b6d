// The plan of a reproduction (reproduction.h): its rows, the stages every row
// shares, each row x seed's train and test, the tables, and the part this
// invocation runs.
#include "reproduction.h"

namespace datnav::reproduction {

std::optional<int> Reproduction::choose_rows() {
  rows = table_rows(args->table);
  if (!args->rows.empty()) {
    std::vector<TableRow> chosen;
    std::stringstream list(args->rows);
    std::string want;
    while (std::getline(list, want, ',')) {
      bool found = false;
      for (const auto& r : rows) {
        if (r.name == want || (!r.variant.empty() && r.variant == want) ||
            (r.variant.empty() && want == "random")) {
          chosen.push_back(r);
          found = true;
        }
      }
      if (!found) return fail("--rows: '" + want + "' is not a row of --table " + args->table);
    }
    rows = chosen;
  }
  if (!args->add_rows.empty()) {
    std::stringstream list(args->add_rows);
    std::string variant;
    while (std::getline(list, variant, ',')) {
      if (auto known = dat::variant_config("cpu", variant); !known)
        return fail("--add-rows: " + known.error().message);
      for (const auto& r : rows)
        if (r.variant == variant) return fail("--add-rows: " + variant + " is a row already");
      rows.push_back({variant == "dat-spatial" ? "DAT (spatial)" : variant, variant});
    }
  }
  return std::nullopt;
}

std::optional<int> Reproduction::plan_stages() {
  out = args->out;
  stages_dir = out / "stages";
  scenes = args->scenes.empty() ? out / "scenes" : fs::path(args->scenes);
  cache = out / "cache";
  val = out / "val.json.gz";
  test = out / "test.json.gz";
  auto preset = dat::preset_config(budget.preset);
  if (!preset) return fail(preset.error().message);
  const std::string features = preset->image_encoder;
  const std::string feature_shape =
      std::to_string(preset->image_channels) + "," + std::to_string(preset->image_grid);

  if (args->scenes.empty()) {
    plan.push_back({"scenes",
                    {"gen-scenes", "--out", scenes.string(), "--types", args->types, "--floorplans",
                     args->floorplans, "--seed", "0", "--pack", args->pack, "--jobs",
                     std::to_string(args->jobs), "--quiet"},
                    stages_dir / "scenes.done",
                    {}});
  }
  const std::string per_type = std::to_string(args->per_type);
  plan.push_back({"val episodes",
                  {"gen-episodes", "--scenes", scenes.string(), "--split", "val", "--per-type",
                   per_type, "--seed", "1", "--out", val.string()},
                  stages_dir / "val.done",
                  {}});
  plan.push_back({"test episodes",
                  {"gen-episodes", "--scenes", scenes.string(), "--split", "test", "--per-type",
                   per_type, "--seed", "2", "--out", test.string()},
                  stages_dir / "test.done",
                  {}});
  plan.push_back({"cache",
                  {"cache", "--scenes", scenes.string(), "--out", cache.string(), "--jobs",
                   std::to_string(args->jobs), "--size", std::to_string(args->size), "--image-size",
                   "0", "--features", features, "--feature-shape", feature_shape, "--detector",
                   args->detector, "--quiet"},
                  stages_dir / "cache.done",
                  {}});
  for (const auto& row : rows) {
    for (int s = 1; s <= args->seeds; ++s) {
      if (auto code = plan_run(row, s)) return *code;
    }
  }
  std::vector<std::string> table_runs, learned_runs;
  for (const auto& row : rows) {
    std::string files;
    for (const auto& rf : runs) {
      if (rf.row == row.name) files += (files.empty() ? "" : ",") + rf.results.string();
    }
    table_runs.push_back(row.name + "=" + files);
    if (!row.variant.empty()) learned_runs.push_back(row.name + "=" + files);
  }
  kind = args->table;
  for (const char* format : {"md", "latex", "csv"}) {
    std::vector<std::string> argv = {"table", "--kind", kind, "--format", format};
    for (const auto& r : table_runs) {
      argv.push_back("--run");
      argv.push_back(r);
    }
    plan.push_back(
        {std::string("table ") + format,
         argv,
         {},
         out / ("table." + std::string(format == std::string("latex") ? "tex" : format))});
  }
  // Where the tables compare learned agents (the baseline first): what the
  // detector saw, SR after its first sight, the share of successes that
  // lost the target, and each row minus the first with its standard error.
  if ((kind == "sota" || kind == "robothor") && !learned_runs.empty()) {
    std::vector<std::string> argv = {"table", "--kind", "sight", "--format", "md"};
    for (const auto& r : learned_runs) {
      argv.push_back("--run");
      argv.push_back(r);
    }
    plan.push_back({"table sight", argv, {}, out / "sight.md"});
  }
  return std::nullopt;
}

// The train (for a learned row) and test stages of seed s of a row.
std::optional<int> Reproduction::plan_run(const TableRow& row, int s) {
  const std::string id =
      (row.variant.empty() ? "random" : row.variant) + "-seed" + std::to_string(s);
  RunFiles rf{row.name,
              row.variant,
              s,
              out / "runs" / id,
              out / "results" / (id + ".jsonl"),
              // The eval seed follows the training seed, so that seeds differ in
              // both the weights and the sampled actions.
              static_cast<std::uint64_t>(1000 + s),
              {},
              {}};
  runs.push_back(rf);
  if (!row.variant.empty()) {
    auto variant = dat::variant_config(budget.preset, row.variant);
    if (!variant) return fail(variant.error().message);
    const bool imitate = variant->pretrain || args->protocol == "equal-start";
    std::vector<std::string> train = {"train",
                                      "--scenes",
                                      scenes.string(),
                                      "--cache",
                                      cache.string(),
                                      "--out",
                                      rf.dir.string(),
                                      "--preset",
                                      budget.preset,
                                      "--variant",
                                      row.variant,
                                      "--seed",
                                      std::to_string(s),
                                      "--envs",
                                      std::to_string(budget.envs),
                                      "--rollout",
                                      std::to_string(budget.rollout),
                                      "--updates",
                                      std::to_string(budget.updates),
                                      "--val-every",
                                      std::to_string(budget.val_every),
                                      "--val-episodes",
                                      val.string(),
                                      "--val-workers",
                                      std::to_string(args->jobs),
                                      "--size",
                                      std::to_string(args->size),
                                      "--detector",
                                      args->detector,
                                      "--quiet"};
    if (args->table == "robothor") {
      // Apartment paths are about 2.5 times a single room's (docs/apartments.md):
      // training episodes get a third of their 300-step limit, as single
      // rooms get 30 of 100.
      train.push_back("--episode-steps");
      train.push_back("100");
    }
    if (imitate) {
      train.push_back("--imitation-updates");
      train.push_back(std::to_string(budget.imitation_updates));
      if (!variant->pretrain) train.push_back("--warm-start");
    }
    runs.back().train = train;
    plan.push_back({"train " + row.name + " seed " + std::to_string(s),
                    train,
                    rf.dir / "train.done",
                    {},
                    static_cast<int>(runs.size())});
  }
  const std::string agent = row.variant.empty() ? "random" : "dat:" + (rf.dir / "best.pt").string();
  std::vector<std::string> test_argv = {"eval",
                                        "--cache",
                                        cache.string(),
                                        "--episodes",
                                        test.string(),
                                        "--agent",
                                        agent,
                                        "--seed",
                                        std::to_string(rf.eval_seed),
                                        "--size",
                                        std::to_string(args->size),
                                        "--workers",
                                        std::to_string(args->jobs),
                                        "--detector",
                                        args->detector};
  if (args->sample) test_argv.push_back("--sample");
  test_argv.insert(test_argv.end(), {"--out", rf.results.string()});  // last (resume check)
  runs.back().test = test_argv;
  plan.push_back({"test " + row.name + " seed " + std::to_string(s),
                  test_argv,
                  out / "results" / (fs::path(rf.results).stem().string() + ".done"),
                  {},
                  static_cast<int>(runs.size())});
  return std::nullopt;
}

std::optional<int> Reproduction::select_stages() {
  // The stages every row shares come before the first chain; the tables after the last.
  const auto first_chain = static_cast<std::size_t>(
      std::find_if(plan.begin(), plan.end(), [](const Stage& st) { return st.chain >= 0; }) -
      plan.begin());
  if (!args->shard.empty()) {
    auto parsed = parse_shard(args->shard);
    if (!parsed) return fail("--shard: " + parsed.error().message);
    shard = *parsed;
  }
  if (args->prepare_only) {
    plan.resize(first_chain);
  } else if (!args->shard.empty()) {
    if (!args->dry_run) {
      for (std::size_t i = 0; i < first_chain; ++i) {
        if (!fs::exists(plan[i].done))
          return fail(out.string() + ": the shared stage '" + plan[i].name +
                      "' has not finished; run the same command with --prepare-only first, "
                      "then the shards");
      }
    }
    std::vector<Stage> mine;
    for (const Stage& st : plan) {
      if (st.chain >= 0 && (st.chain - 1) % shard.second == shard.first) mine.push_back(st);
    }
    plan = std::move(mine);
  }
  partial = args->prepare_only || !args->shard.empty();
  return std::nullopt;
}

}  // namespace datnav::reproduction
