#include "datnav/eval/metrics.h"

#include <gtest/gtest.h>

#include "../sim/test_files.h"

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
  // SNE: h1 10 / (4 + 1) = 2, h3 4 / (1 + 1) = 2.
  EXPECT_NEAR(m.all.sne, 4.0 / 3, 1e-12);
  EXPECT_NEAR(m.all.mean_length, 34.0 / 3, 1e-12);
  // L* >= 5: h1 and h2.
  EXPECT_EQ(m.long_paths.episodes, 2);
  EXPECT_NEAR(m.long_paths.sr, 0.5, 1e-12);
  EXPECT_NEAR(m.long_paths.spl, 0.25, 1e-12);
  EXPECT_NEAR(m.long_paths.sne, 1.0, 1e-12);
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
  EXPECT_FALSE(make_table("sota", {*run}, "html").ok());
  EXPECT_FALSE(make_table("nope", {*run}, "md").ok());
  EXPECT_FALSE(parse_table_run("noequals").ok());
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

}  // namespace
}  // namespace datnav
