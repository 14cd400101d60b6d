#include "datnav/eval/runner.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <algorithm>
#include <fstream>
#include <sstream>

#include "../sim/test_files.h"
#include "datnav/eval/metrics.h"
#include "eval_fixture.h"

namespace datnav {
namespace {

std::vector<std::string> sorted_lines(const std::string& file) {
  std::ifstream in(file);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  std::sort(lines.begin(), lines.end());
  return lines;
}

class Runner : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One folder per process: ctest runs each test of this file in its own process, in parallel.
    dir_ = new std::filesystem::path(std::filesystem::temp_directory_path() /
                                     ("datnav_runner_suite_" + std::to_string(getpid())));
    std::filesystem::remove_all(*dir_);
    std::filesystem::create_directories(*dir_);
    scenes_ = new std::string(testing::write_scene_set(*dir_));
    auto entries = discover_scenes(*scenes_);
    EpisodeGenConfig config;
    config.per_type = 24;
    config.seed = 11;
    auto episodes = generate_episodes(*entries, config);
    episodes_ = new std::string((*dir_ / "test.json.gz").string());
    (void)write_episodes(*episodes, *episodes_, config);
  }
  RunConfig config(const std::string& agent, const std::string& out, int workers) const {
    RunConfig c;
    c.scenes_dir = *scenes_;
    c.episodes_file = *episodes_;
    c.agent = agent;
    c.out = (*dir_ / out).string();
    c.workers = workers;
    c.seed = 5;
    c.progress = false;
    c.environment.render_config.width = c.environment.render_config.height = 64;
    std::filesystem::remove(c.out);
    return c;
  }
  static std::filesystem::path* dir_;
  static std::string* scenes_;
  static std::string* episodes_;
};
std::filesystem::path* Runner::dir_ = nullptr;
std::string* Runner::scenes_ = nullptr;
std::string* Runner::episodes_ = nullptr;

TEST_F(Runner, OracleScoresFullMarks) {
  auto c = config("oracle", "oracle.jsonl", 2);
  auto summary = run_evaluation(c);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  EXPECT_EQ(summary->finished, 24);
  auto records = read_results({c.out});
  ASSERT_TRUE(records.ok());
  const Metrics m = compute_metrics(*records);
  EXPECT_DOUBLE_EQ(m.all.sr, 1.0);
  EXPECT_DOUBLE_EQ(m.all.spl, 1.0);
  for (const auto& r : *records) {
    EXPECT_EQ(r.length, r.optimal) << r.episode_id;
    EXPECT_EQ(r.actions.back(), "Done");
    EXPECT_EQ(r.poses.size(), r.actions.size() + 1);
    EXPECT_GE(r.seen_step_gt, 1);
    EXPECT_EQ(r.seen_step_gt, r.length - 1)
        << "the oracle is done the moment it first sees the target";
    EXPECT_EQ(r.collisions, 0);
  }
}

TEST_F(Runner, SameRecordsWhateverTheNumberOfWorkers) {
  auto one = config("random", "random1.jsonl", 1);
  auto two = config("random", "random2.jsonl", 2);
  ASSERT_TRUE(run_evaluation(one).ok());
  ASSERT_TRUE(run_evaluation(two).ok());
  const auto a = sorted_lines(one.out);
  EXPECT_EQ(a.size(), 24u);
  EXPECT_EQ(a, sorted_lines(two.out));
  // A different seed gives different random walks.
  auto other = config("random", "random3.jsonl", 2);
  other.seed = 6;
  ASSERT_TRUE(run_evaluation(other).ok());
  EXPECT_NE(a, sorted_lines(other.out));
}

TEST_F(Runner, ResumeAfterACrashAndShardsMerge) {
  auto full = config("random", "full.jsonl", 1);
  ASSERT_TRUE(run_evaluation(full).ok());
  const auto expected = sorted_lines(full.out);
  // A crash: 10 complete lines and a torn 11th.
  auto part = config("random", "part.jsonl", 2);
  {
    std::ifstream in(full.out);
    std::ofstream out(part.out);
    std::string line;
    for (int i = 0; i < 10 && std::getline(in, line); ++i) out << line << "\n";
    std::getline(in, line);
    out << line.substr(0, line.size() / 2);
  }
  // Without --resume an existing result file is never overwritten.
  auto refused = run_evaluation(part);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("--resume"), std::string::npos);
  part.resume = true;
  auto resumed = run_evaluation(part);
  ASSERT_TRUE(resumed.ok()) << resumed.error().message;
  EXPECT_EQ(resumed->skipped, 10);
  EXPECT_EQ(resumed->finished, 14);
  EXPECT_EQ(sorted_lines(part.out), expected);
  // Shards 0/3, 1/3, 2/3 merge into the full run.
  std::vector<std::string> files;
  for (int i = 0; i < 3; ++i) {
    auto shard = config("random", "shard" + std::to_string(i) + ".jsonl", 1);
    shard.shard_index = i;
    shard.shard_count = 3;
    auto s = run_evaluation(shard);
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(s->total, 8);
    files.push_back(shard.out);
  }
  auto merged = read_results(files);
  ASSERT_TRUE(merged.ok());
  std::vector<std::string> lines;
  for (const auto& r : *merged) lines.push_back(record_to_json_line(r));
  std::sort(lines.begin(), lines.end());
  EXPECT_EQ(lines, expected);
}

TEST_F(Runner, StopFlagEndsCleanly) {
  auto c = config("random", "stopped.jsonl", 2);
  std::atomic<bool> stop{true};
  auto s = run_evaluation(c, &stop);
  ASSERT_TRUE(s.ok());
  EXPECT_TRUE(s->interrupted);
  EXPECT_EQ(s->finished, 0);
}

TEST_F(Runner, BadInput) {
  auto c = config("nonsense", "bad.jsonl", 1);
  EXPECT_FALSE(run_evaluation(c).ok());
  c = config("random", "bad.jsonl", 1);
  c.episodes_file = "/nonexistent.json.gz";
  auto missing = run_evaluation(c);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("/nonexistent.json.gz"), std::string::npos);
  EXPECT_FALSE(parse_shard("3/3").ok());
  EXPECT_FALSE(parse_shard("a").ok());
  EXPECT_EQ(parse_shard("1/4")->second, 4);
}

}  // namespace
}  // namespace datnav
