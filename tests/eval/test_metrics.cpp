#include "datnav/eval/metrics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "test_files.h"

namespace datnav {
namespace {

const std::string kHand = std::string(DATNAV_SOURCE_DIR) + "/tests/eval/hand_results.jsonl";
const std::string kHand2 = std::string(DATNAV_SOURCE_DIR) + "/tests/eval/hand_results_seed2.jsonl";

// hand_results.jsonl, worked out by hand:
//   h1 kitchen: success, L 10, L* 5, seen 6 (gt) / 7 (detector)
//   h2 bedroom: failure, L 20, L* 8, never seen
//   h3 kitchen: success, L 4,  L* 4, seen 3 (gt) / never (detector)
TEST(Metrics, WorkedOutByHand) {
  auto records = read_results({kHand});
  ASSERT_TRUE(records.ok()) << records.error().message;
  const Metrics m = compute_metrics(*records);
  EXPECT_EQ(m.all.episodes, 3);
  EXPECT_NEAR(m.all.sr, 2.0 / 3, 1e-12);
  EXPECT_NEAR(m.all.spl, (5.0 / 10 + 0 + 4.0 / 4) / 3, 1e-12);
  // SNE by the detector: h1 seen at 7, 10 / (3 + 1) = 2.5; h3 never seen by
  // it, 4 / (4 + 1) = 0.8. By ground truth: h1 10 / (4 + 1) = 2, h3 4 / (1 + 1) = 2.
  EXPECT_NEAR(m.all.sne, 3.3 / 3, 1e-12);
  EXPECT_NEAR(m.all.sne_gt, 4.0 / 3, 1e-12);
  EXPECT_NEAR(m.all.mean_length, 34.0 / 3, 1e-12);
  // L* >= 5: h1 and h2.
  EXPECT_EQ(m.long_paths.episodes, 2);
  EXPECT_NEAR(m.long_paths.sr, 0.5, 1e-12);
  EXPECT_NEAR(m.long_paths.spl, 0.25, 1e-12);
  EXPECT_NEAR(m.long_paths.sne, 1.25, 1e-12);
  EXPECT_NEAR(m.long_paths.sne_gt, 1.0, 1e-12);
  // Phase split, ground truth: search 6 + 20 + 3, navigate 4 + 0 + 1.
  const PhaseSplit& g = m.phase_gt;
  EXPECT_NEAR(g.path_all, 34.0 / 3, 1e-12);
  EXPECT_NEAR(g.path_search, 29.0 / 3, 1e-12);
  EXPECT_NEAR(g.path_navigate, 5.0 / 3, 1e-12);
  EXPECT_EQ(g.seen_episodes, 2);
  EXPECT_NEAR(g.sr_seen, 1.0, 1e-12);
  EXPECT_NEAR(g.rotation_search, 9.0 / 29, 1e-12);  // 3 + 5 + 1 rotations in 6 + 20 + 3 actions
  EXPECT_NEAR(g.rotation_navigate, 1.0 / 5, 1e-12);
  // Detector: h1 seen at 7, h3 never.
  const PhaseSplit& d = m.phase_detector;
  EXPECT_NEAR(d.path_search, 31.0 / 3, 1e-12);
  EXPECT_NEAR(d.path_navigate, 1.0, 1e-12);
  EXPECT_EQ(d.seen_episodes, 1);
  EXPECT_NEAR(d.rotation_search, 9.0 / 31, 1e-12);
  EXPECT_NEAR(d.rotation_navigate, 1.0 / 3, 1e-12);
  // Successes h1 and h3: h1's detector lost the target at step 9, after its
  // first sight at 7; h3 never saw it.
  EXPECT_EQ(d.successes, 2);
  EXPECT_NEAR(d.lost_after_sight, 0.5, 1e-12);
  // Breakdowns.
  EXPECT_EQ(m.by_room_type.at("kitchen").episodes, 2);
  EXPECT_NEAR(m.by_room_type.at("kitchen").sr, 1.0, 1e-12);
  EXPECT_NEAR(m.by_category.at("Book").sr, 0.0, 1e-12);
}

TEST(Metrics, TablesShowMeanAndSampleSdOverSeeds) {
  auto run = parse_table_run("Hand=" + kHand + "," + kHand2);
  ASSERT_TRUE(run.ok());
  EXPECT_EQ(run->files.size(), 2u);
  auto md = make_table("sota", {*run}, "md");
  ASSERT_TRUE(md.ok()) << md.error().message;
  // SR 66.67 and 100: mean 83.33, sample sd 23.57.
  EXPECT_NE(md->find("| Hand | 83.33 ± 23.57 |"), std::string::npos) << *md;
  auto latex = make_table("sota", {*run}, "latex");
  ASSERT_TRUE(latex.ok());
  EXPECT_NE(latex->find("$83.33_{\\pm23.57}$"), std::string::npos) << *latex;
  auto csv = make_table("phase", {*run}, "csv");
  ASSERT_TRUE(csv.ok());
  EXPECT_NE(csv->find("Hand,"), std::string::npos);
  EXPECT_NE(csv->find(",detector>0.4\n"), std::string::npos) << *csv;
  // Every caption names its "seen" definition; the detector's is the default.
  EXPECT_NE(md->find("the agent's detector first sees the target (confidence > 0.4)"),
            std::string::npos)
      << *md;
  EXPECT_NE(latex->find("% SNE and the phase split"), std::string::npos) << *latex;
  auto gt = make_table("sota", {*run}, "md", "gt");
  ASSERT_TRUE(gt.ok());
  EXPECT_NE(gt->find("first visible (ground truth)"), std::string::npos) << *gt;
  EXPECT_FALSE(make_table("sota", {*run}, "md", "sometimes").ok());
  EXPECT_FALSE(make_table("sota", {*run}, "html").ok());
  EXPECT_FALSE(make_table("nope", {*run}, "md").ok());
  EXPECT_FALSE(parse_table_run("noequals").ok());
  // The caption says what the cells are.
  EXPECT_NE(md->find("mean ± sd over 2 seeds per row."), std::string::npos) << *md;
  EXPECT_NE(latex->find("mean +- sd over 2 seeds per row."), std::string::npos) << *latex;
  auto one = parse_table_run("Hand=" + kHand);
  ASSERT_TRUE(one.ok());
  auto single = make_table("sota", {*one}, "md");
  ASSERT_TRUE(single.ok());
  EXPECT_NE(single->find("one run per row (no spread over seeds)."), std::string::npos) << *single;
  EXPECT_EQ(single->find("±"), std::string::npos) << *single;
  auto mixed = make_table("sota", {*one, *run}, "md");
  ASSERT_TRUE(mixed.ok());
  EXPECT_NE(mixed->find("over the seeds of each row (1 to 2; a row of one run has no sd)"),
            std::string::npos)
      << *mixed;
}

// A partial table: a row short of its seeds keeps its cells and is named in
// the caption; a row with none is marked in every format; the sight table
// refuses a row without files.
TEST(Metrics, PartialTablesMarkWhatIsMissing) {
  TableRun two{"Hand", {kHand, kHand2}, 3};
  TableRun none{"Later", {}, 3};
  auto md = make_table("ablation", {two, none}, "md");
  ASSERT_TRUE(md.ok()) << md.error().message;
  EXPECT_NE(md->find("| Hand | 83.33 ± 23.57 |"), std::string::npos) << *md;
  EXPECT_NE(md->find("| Later | — | — | — | — | — | — |"), std::string::npos) << *md;
  EXPECT_NE(md->find("partial table, seeds so far: Hand 2 of 3, Later 0 of 3 (— none yet)"),
            std::string::npos)
      << *md;
  auto latex = make_table("ablation", {two, none}, "latex");
  ASSERT_TRUE(latex.ok());
  EXPECT_NE(latex->find("Later & -- & -- & -- & -- & -- & -- \\\\"), std::string::npos) << *latex;
  EXPECT_NE(latex->find("Later 0 of 3 (-- none yet)"), std::string::npos) << *latex;
  auto csv = make_table("ablation", {two, none}, "csv");
  ASSERT_TRUE(csv.ok());
  EXPECT_NE(csv->find("Later,,,,,,,,,,,,,detector>0.4"), std::string::npos) << *csv;
  // A full table says nothing of the sort.
  TableRun full{"Hand", {kHand, kHand2}, 2};
  auto whole = make_table("ablation", {full}, "md");
  ASSERT_TRUE(whole.ok());
  EXPECT_EQ(whole->find("partial"), std::string::npos) << *whole;
  EXPECT_EQ(*whole, *make_table("ablation", {TableRun{"Hand", {kHand, kHand2}, 0}}, "md"));
  // Nothing at all, or a sight row without files: refused.
  EXPECT_FALSE(make_table("ablation", {none}, "md").ok());
  EXPECT_FALSE(make_table("sight", {two, none}, "md").ok());
}

// The memory table: the metrics of the records, then the run's own columns
// (one memory figure; the seeds' throughputs averaged).
TEST(Metrics, MemoryTableShowsTheMemoryAndTheThroughputOfEachRow) {
  TableRun run{"TOMG 10 nodes", {kHand, kHand2}, 2};
  run.memory_bytes = 2048;
  run.steps_per_second = {1000.0, 3000.0};
  TableRun unknown{"Object 10 nodes", {kHand}, 1};
  auto md = make_table("memory", {run, unknown}, "md");
  ASSERT_TRUE(md.ok()) << md.error().message;
  EXPECT_NE(md->find("| Memory | L>=5 SR (%) | L>=5 SPL (%) | L>=5 SNE (%) | ALL SR (%) | "
                     "KiB/agent | Train steps/s |"),
            std::string::npos)
      << *md;
  // ALL SR 83.33 ± 23.57 (as the SOTA table's), 2 KiB, (1000 + 3000) / 2 steps/s.
  EXPECT_NE(md->find("| 83.33 ± 23.57 | 2.00 | 2000 |"), std::string::npos) << *md;
  EXPECT_NE(md->find("| n/a | n/a |"), std::string::npos) << *md;  // nothing known of it
  EXPECT_NE(md->find("KiB/agent: the memory an agent's navigation thinking reads"),
            std::string::npos);
  auto csv = make_table("memory", {run}, "csv");
  ASSERT_TRUE(csv.ok());
  EXPECT_NE(csv->find("Memory,L>=5 SR mean,L>=5 SR sd,"), std::string::npos) << *csv;
  EXPECT_NE(csv->find(",2.0000,0.0000,2000.0000,1414.2136,"), std::string::npos) << *csv;
  auto latex = make_table("memory", {run}, "latex");
  ASSERT_TRUE(latex.ok());
  EXPECT_NE(latex->find("KiB/agent & Train steps/s"), std::string::npos) << *latex;
  EXPECT_NE(latex->find("TOMG 10 nodes & "), std::string::npos) << *latex;
}

// A record with only what the sight table reads.
EpisodeRecord sight_record(const std::string& id, bool success, int seen, int lost) {
  EpisodeRecord r;
  r.episode_id = id;
  r.scene_id = "kitchen_22";
  r.room_type = "kitchen";
  r.object_category = "Toaster";
  r.agent = "hand";
  r.success = success;
  r.length = 10;
  r.optimal = 5;
  r.seen_step_gt = seen;
  r.seen_step_detector = seen;
  r.lost_step_detector = lost;
  return r;
}

// The sight table, worked out by hand. A seed 1: a success seen at 2 and lost
// at 4, a failure never seen: SR 50, seen 50, SR after sight 100, lost 100.
// A seed 2: two successes seen and never lost: SR 100, seen 100, lost 0.
// B: two seeds of two successes never lost: SR 100 +- 0, lost 0 +- 0.
// B - A on SR: 100 - 75 = +25, standard error sqrt(35.36^2 / 2 + 0) = 25.
TEST(Metrics, SightTableGivesDifferencesWithTheirStandardError) {
  const auto dir = testing::temp_folder();
  auto write = [&](const std::string& name, const std::vector<EpisodeRecord>& records) {
    const std::string path = (dir / name).string();
    std::ofstream out(path);
    for (const auto& r : records) out << record_to_json_line(r) << "\n";
    return path;
  };
  const std::string a1 =
      write("a1.jsonl", {sight_record("e1", true, 2, 4), sight_record("e2", false, -1, -1)});
  const std::string a2 =
      write("a2.jsonl", {sight_record("e1", true, 2, -1), sight_record("e2", true, 1, -1)});
  const std::string b1 =
      write("b1.jsonl", {sight_record("e1", true, 0, -1), sight_record("e2", true, 3, -1)});
  const std::string b2 =
      write("b2.jsonl", {sight_record("e1", true, 1, -1), sight_record("e2", true, 2, -1)});
  auto a = parse_table_run("A=" + a1 + "," + a2), b = parse_table_run("B=" + b1 + "," + b2);
  ASSERT_TRUE(a.ok() && b.ok());
  auto md = make_table("sight", {*a, *b}, "md");
  ASSERT_TRUE(md.ok()) << md.error().message;
  EXPECT_NE(md->find("| A | 75.00 ± 35.36 |"), std::string::npos) << *md;
  // Seen 75 +- 35.36, SR after sight 100 +- 0, lost 50 +- 70.71.
  EXPECT_NE(md->find("| 75.00 ± 35.36 | 100.00 ± 0.00 | 50.00 ± 70.71 |"), std::string::npos)
      << *md;
  EXPECT_NE(md->find("| B − A | +25.00 ± 25.00 |"), std::string::npos) << *md;
  // Lost after sight: 0 - 50 = -50, standard error 70.71 / sqrt(2) = 50.
  EXPECT_NE(md->find("| -50.00 ± 50.00 |"), std::string::npos) << *md;
  auto csv = make_table("sight", {*a, *b}, "csv");
  ASSERT_TRUE(csv.ok());
  EXPECT_NE(csv->find("B − A,25.0000,25.0000,"), std::string::npos) << *csv;
  auto latex = make_table("sight", {*a, *b}, "latex");
  ASSERT_TRUE(latex.ok());
  EXPECT_NE(latex->find("B $-$ A & $+25.00_{\\pm25.00}$"), std::string::npos) << *latex;
  // Records written before datnav stored the lost step (no lost_step_detector):
  // n/a, never a silent 0.
  const std::string before = (dir / "before.jsonl").string();
  testing::write_file(before, R"({"episode_id": "h1", "success": true, "L": 10, "L_star": 5, )"
                              R"("seen_step_detector": 7})"
                              "\n");
  auto old = parse_table_run("Old=" + before);
  auto with_old = make_table("sight", {*old, *b}, "md");
  ASSERT_TRUE(with_old.ok());
  EXPECT_NE(with_old->find("| 100.00 | n/a |"), std::string::npos) << *with_old;
  EXPECT_NE(with_old->find("| +0.00 | n/a |"), std::string::npos) << *with_old;
  // The sight is the detector's: the ground-truth definition is refused.
  EXPECT_FALSE(make_table("sight", {*a}, "md", "gt").ok());
  std::filesystem::remove_all(dir);
}

// A lost step must come after the first sight.
TEST(Metrics, ALostStepBeforeTheFirstSightIsRefused) {
  const auto dir = testing::temp_folder();
  const std::string path = (dir / "bad.jsonl").string();
  {
    std::ofstream out(path);
    out << record_to_json_line(sight_record("e1", true, 5, 3)) << "\n";
  }
  auto records = read_results({path});
  ASSERT_FALSE(records.ok());
  EXPECT_NE(records.error().message.find("lost_step_detector"), std::string::npos)
      << records.error().message;
  EXPECT_NE(records.error().message.find("bad.jsonl"), std::string::npos);
  std::filesystem::remove_all(dir);
}

// Committed records are gzip JSON lines (results/): read as the plain file.
TEST(Metrics, GzipResultFilesReadAsThePlainFile) {
  const auto dir = testing::temp_folder();
  const std::string gz = (dir / "hand.jsonl.gz").string();
  ASSERT_EQ(std::system(("gzip -c '" + kHand + "' > '" + gz + "'").c_str()), 0);
  auto plain = read_results({kHand});
  auto packed = read_results({gz});
  ASSERT_TRUE(plain.ok() && packed.ok()) << (packed.ok() ? "" : packed.error().message);
  ASSERT_EQ(plain->size(), packed->size());
  for (std::size_t i = 0; i < plain->size(); ++i)
    EXPECT_EQ(record_to_json_line((*plain)[i]), record_to_json_line((*packed)[i]));
  auto a = parse_table_run("Hand=" + kHand), b = parse_table_run("Hand=" + gz);
  EXPECT_EQ(*make_table("sota", {*a}, "md"), *make_table("sota", {*b}, "md"));
  auto missing = read_results({(dir / "missing.jsonl.gz").string()});
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("missing.jsonl.gz"), std::string::npos);
  std::filesystem::remove_all(dir);
}

// The RoboTHOR and structures tables end with the mean episode length: the
// hand records' L are 10, 20 and 4 actions (34 / 3 = 11.33), no percent sign.
TEST(Metrics, RobothorAndStructuresTablesEndWithTheEpisodeLength) {
  auto run = parse_table_run("Hand=" + kHand);
  ASSERT_TRUE(run.ok());
  for (const char* kind : {"robothor", "structures"}) {
    auto md = make_table(kind, {*run}, "md");
    ASSERT_TRUE(md.ok()) << md.error().message;
    EXPECT_NE(md->find("| L>=5 SNE (%) | Episode Length |\n"), std::string::npos) << *md;
    EXPECT_NE(md->find(" | 11.33 |\n"), std::string::npos) << *md;
    auto latex = make_table(kind, {*run}, "latex");
    ASSERT_TRUE(latex.ok());
    EXPECT_NE(latex->find("\\begin{tabular}{c|ccc|ccc|c}"), std::string::npos) << *latex;
    EXPECT_NE(latex->find("\\multirow{2}{*}{Episode Length}"), std::string::npos) << *latex;
    EXPECT_NE(latex->find(" & 11.33 \\\\\n"), std::string::npos) << *latex;
  }
  EXPECT_NE(make_table("robothor", {*run}, "md")->find("| Method |"), std::string::npos);
  // The other kinds keep their seven columns.
  auto sota = make_table("sota", {*run}, "md");
  ASSERT_TRUE(sota.ok());
  EXPECT_EQ(sota->find("Episode Length"), std::string::npos) << *sota;
}

TEST(Metrics, MergingShardsAndBadLines) {
  // The same record twice (overlapping shards) merges; a changed one is an error.
  auto merged = read_results({kHand, kHand2});
  ASSERT_TRUE(merged.ok());
  EXPECT_EQ(merged->size(), 3u);
  const auto dir = testing::temp_folder();
  testing::write_file(
      dir / "conflict.jsonl",
      R"({"episode_id": "h1", "success": false, "L": 3, "L_star": 5, "actions": ["Done", "Done", "Done"]})"
      "\n");
  auto conflict = read_results({kHand, (dir / "conflict.jsonl").string()});
  ASSERT_FALSE(conflict.ok());
  EXPECT_NE(conflict.error().message.find("conflict.jsonl:1"), std::string::npos);
  testing::write_file(dir / "bad.jsonl", "{\"episode_id\": \"x\"}\n");
  auto bad = read_results({(dir / "bad.jsonl").string()});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("bad.jsonl:1"), std::string::npos);
  EXPECT_FALSE(read_results({(dir / "missing.jsonl").string()}).ok());
}

TEST(Metrics, RecordsOfDifferentRunsAreRefusedUnlessMerged) {
  const auto dir = testing::temp_folder();
  const std::string line =
      R"("success": true, "L": 2, "L_star": 2, "actions": ["MoveAhead", "Done"])";
  auto record = [&](const std::string& id, const std::string& agent, int seed,
                    const std::string& run) {
    return "{\"episode_id\": \"" + id + "\", \"agent\": \"" + agent +
           "\", \"seed\": " + std::to_string(seed) +
           (run.empty() ? "" : ", \"run\": \"" + run + "\"") + ", " + line + "}\n";
  };
  const auto a = (dir / "a.jsonl").string(), b = (dir / "b.jsonl").string(),
             c = (dir / "c.jsonl").string(), d = (dir / "d.jsonl").string();
  testing::write_file(a, record("e1", "random", 1, "r1") + record("e2", "random", 1, "r1"));
  testing::write_file(b, record("e3", "random", 1, "r1"));  // another shard of run r1
  testing::write_file(c, record("e3", "random", 1, "r2"));  // same agent and seed, other run
  testing::write_file(d, record("e3", "oracle", 1, ""));    // an old file: no run id
  auto shards = read_results({a, b});
  ASSERT_TRUE(shards.ok()) << shards.error().message;
  EXPECT_EQ(shards->size(), 3u);
  for (const auto& other : {c, d}) {
    auto mixed = read_results({a, other});
    ASSERT_FALSE(mixed.ok());
    EXPECT_NE(mixed.error().message.find(other + ":1"), std::string::npos) << mixed.error().message;
    EXPECT_NE(mixed.error().message.find("--merge-runs"), std::string::npos);
    EXPECT_TRUE(read_results({a, other}, /*merge_runs=*/true).ok());
  }
  // One file holding two runs is refused as well.
  testing::write_file(d, record("e1", "random", 1, "") + record("e2", "random", 2, ""));
  EXPECT_FALSE(read_results({d}).ok());
}

TEST(Metrics, NumbersOutOfRangeAndUnreadableFilesAreNamed) {
  const auto dir = testing::temp_folder();
  const auto file = (dir / "big.jsonl").string();
  testing::write_file(file, R"({"episode_id": "x", "success": true, "L": 1e999, "L_star": 2})"
                            "\n");
  auto big = read_results({file});
  ASSERT_FALSE(big.ok());
  EXPECT_EQ(big.error().message, file + ":1: L: number 1e999 is out of range");
  testing::write_file(file, R"({"episode_id": "x", "success": true, "L": 3000000000, "L_star": 2})"
                            "\n");
  big = read_results({file});
  ASSERT_FALSE(big.ok());
  EXPECT_NE(big.error().message.find("L: number 3000000000 is out of range"), std::string::npos)
      << big.error().message;
  auto folder = read_results({dir.string()});
  ASSERT_FALSE(folder.ok());
  EXPECT_NE(folder.error().message.find("is a folder"), std::string::npos);
}

// `metrics --json` reads the files in order and scores what it read: the same
// records in another order (shards listed differently, a resumed run) must
// give the same bytes, although floating-point sums depend on their order.
TEST(Metrics, JsonIsTheSameWhateverTheOrderOfTheRecords) {
  const char* rooms[] = {"kitchen", "living_room", "bedroom", "bathroom"};
  const char* targets[] = {"Toaster", "Book", "Laptop", "Sink", "Television"};
  std::mt19937 rng(7);
  std::vector<std::string> lines;
  for (int i = 0; i < 300; ++i) {
    EpisodeRecord r;
    r.episode_id = "e" + std::to_string(i);
    r.scene_id = "scene_" + std::to_string(i % 7);
    r.room_type = rooms[i % 4];
    r.object_category = targets[i % 5];
    r.agent = "random";
    r.optimal = 2 + static_cast<int>(rng() % 30);
    r.length = 1 + static_cast<int>(rng() % 200);
    r.success = rng() % 3 != 0;
    r.seen_step_gt = rng() % 4 == 0 ? -1 : static_cast<int>(rng() % (r.length + 1));
    r.seen_step_detector = rng() % 4 == 0 ? -1 : static_cast<int>(rng() % (r.length + 1));
    for (int a = 0; a < r.length; ++a) r.actions.push_back(a % 3 ? "MoveAhead" : "RotateLeft");
    lines.push_back(record_to_json_line(r) + "\n");
  }
  const auto dir = testing::temp_folder();
  auto json_of = [&](const std::vector<std::string>& order) {
    const auto file = (dir / "shuffled.jsonl").string();
    std::string text;
    for (const auto& line : order) text += line;
    testing::write_file(file, text);
    auto records = read_results({file});
    EXPECT_TRUE(records.ok()) << records.error().message;
    return records.ok() ? metrics_json(compute_metrics(*records)) : std::string();
  };
  const std::string first = json_of(lines);
  ASSERT_FALSE(first.empty());
  for (int shuffle = 0; shuffle < 10; ++shuffle) {
    std::shuffle(lines.begin(), lines.end(), rng);
    EXPECT_EQ(json_of(lines), first) << "shuffle " << shuffle;
  }
}

}  // namespace
}  // namespace datnav
