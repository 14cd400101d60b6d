#include "datnav/eval/runner.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <algorithm>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "datnav/agent/agent.h"
#include "datnav/base/file_io.h"
#include "datnav/eval/metrics.h"
#include "eval_fixture.h"
#include "test_files.h"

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
  // The folder stays only where a test failed (to look at what it wrote).
  static void TearDownTestSuite() {
    const auto* suite = ::testing::UnitTest::GetInstance()->current_test_suite();
    std::error_code ec;
    if (suite && !suite->Failed()) std::filesystem::remove_all(*dir_, ec);
  }
  RunConfig config(const std::string& agent, const std::string& out, int workers) const {
    RunConfig c;
    c.scenes_dir = *scenes_;
    c.episodes_file = *episodes_;
    c.agent = agent;
    c.out = (*dir_ / out).string();
    c.workers = workers;
    c.seed = 5;
    c.environment.render_config.set_image_size(64);
    std::filesystem::remove(c.out);
    return c;
  }
  // A finished run's records, its episodes (checked against the scenes) and
  // the environment settings its workers used.
  struct FinishedRun {
    std::vector<EpisodeRecord> records;
    std::vector<Episode> episodes;
    EnvironmentConfig environment;
    const Episode& episode(const std::string& id) const {
      return *std::find_if(episodes.begin(), episodes.end(),
                           [&](const Episode& e) { return e.episode_id == id; });
    }
  };
  static void run_and_read(const RunConfig& c, FinishedRun& run) {
    ASSERT_TRUE(run_evaluation(c).ok());
    auto read = read_results({c.out});
    ASSERT_TRUE(read.ok());
    run.records = std::move(read).value();
    auto episodes = read_episodes(c.episodes_file);
    ASSERT_TRUE(episodes.ok());
    run.episodes = std::move(episodes).value();
    auto scenes = discover_scenes(c.scenes_dir);
    ASSERT_TRUE(scenes.ok());
    ASSERT_TRUE(validate_against(run.episodes, *scenes, c.protocol, c.episodes_file).ok());
    run.environment = c.environment;
    run.environment.detector.seed = c.seed;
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

// Progress goes to the caller's callback (the library prints nothing): counts
// that only grow, and one last call with the run's totals.
TEST_F(Runner, ProgressIsReportedToTheCallerAndEndsWithTheTotals) {
  auto c = config("random", "progress.jsonl", 2);
  std::vector<RunProgress> calls;
  c.progress = [&](const RunProgress& p) { calls.push_back(p); };
  ::testing::internal::CaptureStderr();
  auto summary = run_evaluation(c);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  ASSERT_FALSE(calls.empty());
  EXPECT_TRUE(calls.back().last);
  EXPECT_EQ(calls.back().finished, 24);
  EXPECT_EQ(calls.back().total, 24u);
  EXPECT_EQ(calls.back().successes, summary->successes);
  for (std::size_t i = 0; i + 1 < calls.size(); ++i) {
    EXPECT_FALSE(calls[i].last);
    EXPECT_LE(calls[i].finished, calls[i + 1].finished);
    EXPECT_LE(calls[i].seconds, calls[i + 1].seconds);
  }
}

// The CLI's bar, worked by hand: 3 of 10 in 1.5 s is 2.0 ep/s, 7 left is 3.5 s
// (shown rounded, 0m04s), 1 success of 3 is 33.3 %.
TEST(RunProgressBar, DrawsTheCountsRateEtaAndSr) {
  ::testing::internal::CaptureStderr();
  draw_run_progress({3, 10, 1, 1.5, false});
  draw_run_progress({10, 10, 4, 5.0, true});
  draw_run_progress({0, 0, 0, 1.0, true});  // nothing to run: nothing drawn
  EXPECT_EQ(::testing::internal::GetCapturedStderr(),
            "\r[" + std::string(9, '=') + std::string(21, ' ') +
                "] 3/10 episodes  2.0 ep/s  ETA 0m04s  SR 33.3%   "
                "\r[" +
                std::string(30, '=') + "] 10/10 episodes  2.0 ep/s  ETA 0m00s  SR 40.0%   \n");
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
TEST_F(Runner, EachSceneIsBuiltOncePerRunWhateverTheNumberOfWorkers) {
  // "walk" never calls Done: every episode runs to the step limit, with rendering.
  std::vector<std::string> first;
  for (int workers : {1, 2, 3, 8}) {
    auto c = config("walk", "walk" + std::to_string(workers) + ".jsonl", workers);
    c.max_steps = 6;
    auto summary = run_evaluation(c);
    ASSERT_TRUE(summary.ok()) << summary.error().message;
    auto records = read_results({c.out});
    ASSERT_TRUE(records.ok());
    std::set<std::string> scenes;
    for (const auto& r : *records) {
      scenes.insert(r.scene_id);
      EXPECT_EQ(r.length, 6) << r.episode_id;
      EXPECT_FALSE(r.called_done);
    }
    ASSERT_EQ(scenes.size(), 2u);  // test floorplans 22 and 24
    // Once per scene; with more workers than scenes, scene blocks are split so
    // that every worker has one (24 episodes: at most 24 blocks).
    EXPECT_EQ(summary->scenes_built, std::max(2, workers)) << workers << " workers";
    const auto lines = sorted_lines(c.out);
    EXPECT_EQ(lines.size(), 24u);
    if (first.empty()) {
      first = lines;
    } else {
      EXPECT_EQ(lines, first) << workers << " workers";
    }
  }
}

TEST_F(Runner, StepLimitPerRoomType) {
  // "walk" never calls Done, so each episode runs to its room type's limit:
  // 100 steps, 200 in living rooms (docs/design.md), 300 in apartments.
  auto episodes = read_episodes(*episodes_);
  ASSERT_TRUE(episodes.ok()) << episodes.error().message;
  std::vector<Episode> three(episodes->begin(), episodes->begin() + 3);
  three[0].room_type = "living_room";
  three[1].room_type = "kitchen";
  three[2].room_type = "apartment";
  const std::string file = (*dir_ / "limits.json.gz").string();
  ASSERT_TRUE(write_episodes(three, file, EpisodeGenConfig{}).ok());
  auto c = config("walk", "limits.jsonl", 1);
  c.episodes_file = file;
  c.render = false;
  ASSERT_TRUE(run_evaluation(c).ok());
  auto records = read_results({c.out});
  ASSERT_TRUE(records.ok()) << records.error().message;
  ASSERT_EQ(records->size(), 3u);
  std::map<std::string, int> length;
  for (const auto& r : *records) length[r.room_type] = r.length;
  EXPECT_EQ(length["living_room"], 200);
  EXPECT_EQ(length["kitchen"], 100);
  EXPECT_EQ(length["apartment"], 300);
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

TEST_F(Runner, FullDiskStopsWithAClearErrorKeepsCompleteRecordsAndResumes) {
  auto full = config("random", "disk_full_reference.jsonl", 1);
  ASSERT_TRUE(run_evaluation(full).ok());
  const auto expected = sorted_lines(full.out);
  auto c = config("random", "disk_full.jsonl", 2);
  // The file may not grow past 3000 bytes: a few records fit, then writes fail (EFBIG).
  const auto child = testing::run_with_file_size_limit(3000, [&](std::string& out) {
    auto s = run_evaluation(c);
    if (s) {
      out = "finished " + std::to_string(s->finished);
      return 0;
    }
    out = s.error().message;
    return 1;
  });
  ASSERT_EQ(child.exit_code, 1) << child.output;
  EXPECT_NE(child.output.find(c.out), std::string::npos) << child.output;
  EXPECT_NE(child.output.find("disk full"), std::string::npos) << child.output;
  EXPECT_NE(child.output.find("--resume"), std::string::npos) << child.output;
  // Every line in the file is a complete record; none is torn.
  const std::string text = testing::file_text(c.out);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  EXPECT_LE(text.size(), 3000u);
  auto kept = read_results({c.out});
  ASSERT_TRUE(kept.ok()) << kept.error().message;
  EXPECT_GT(kept->size(), 0u);
  EXPECT_LT(kept->size(), 24u);
  // Space freed: --resume finishes the run, identical to an uninterrupted one.
  c.resume = true;
  auto resumed = run_evaluation(c);
  ASSERT_TRUE(resumed.ok()) << resumed.error().message;
  EXPECT_EQ(resumed->skipped, static_cast<int>(kept->size()));
  EXPECT_EQ(sorted_lines(c.out), expected);
}

TEST_F(Runner, ResumeRefusesRecordsOfAnotherRun) {
  auto first = config("random", "other_run.jsonl", 1);
  first.shard_index = 0;
  first.shard_count = 2;
  ASSERT_TRUE(run_evaluation(first).ok());
  const std::string before = testing::file_text(first.out);
  // Another seed, another agent, another step limit: refused, file untouched.
  for (int variant = 0; variant < 3; ++variant) {
    auto c = first;
    c.shard_index = 1;
    c.resume = true;
    if (variant == 0) c.seed = 6;
    if (variant == 1) c.agent = "oracle";
    if (variant == 2) c.max_steps = 50;
    auto refused = run_evaluation(c);
    ASSERT_FALSE(refused.ok()) << variant;
    EXPECT_NE(refused.error().message.find("another run"), std::string::npos)
        << refused.error().message;
    EXPECT_EQ(testing::file_text(first.out), before) << variant;
  }
  // The same run (its other shard into the same file) is accepted.
  auto same = first;
  same.shard_index = 1;
  same.resume = true;
  auto accepted = run_evaluation(same);
  ASSERT_TRUE(accepted.ok()) << accepted.error().message;
  EXPECT_EQ(accepted->finished, 12);
}

TEST_F(Runner, ResumeOnlyDropsAnUnterminatedLastLine) {
  auto full = config("random", "terminated_reference.jsonl", 1);
  ASSERT_TRUE(run_evaluation(full).ok());
  const std::string text = testing::file_text(full.out);
  // A complete, newline-terminated but invalid last line is an error, not a torn write.
  auto c = config("random", "terminated_bad.jsonl", 1);
  testing::write_file(c.out, text + "{\"episode_id\": \"x\"}\n");
  c.resume = true;
  auto refused = run_evaluation(c);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find(":25"), std::string::npos) << refused.error().message;
  EXPECT_EQ(testing::file_text(c.out), text + "{\"episode_id\": \"x\"}\n");
  // An unterminated one is dropped, and the caller is told (the library
  // itself prints nothing).
  testing::write_file(c.out, text + "{\"episode_id\": \"x\"");
  std::vector<std::string> warnings;
  c.warning = [&](const std::string& w) { warnings.push_back(w); };
  auto resumed = run_evaluation(c);
  ASSERT_TRUE(resumed.ok()) << resumed.error().message;
  EXPECT_EQ(resumed->skipped, 24);
  EXPECT_EQ(testing::file_text(c.out), text);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], c.out + ":25: dropped an incomplete last line (18 bytes)");
}

TEST_F(Runner, AnUnreadableResultFileIsNeverTruncated) {
  if (geteuid() == 0) GTEST_SKIP() << "root reads every file";
  auto full = config("random", "unreadable.jsonl", 1);
  ASSERT_TRUE(run_evaluation(full).ok());
  const auto size = std::filesystem::file_size(full.out);
  std::filesystem::permissions(full.out, std::filesystem::perms::owner_write);
  full.resume = true;
  auto refused = run_evaluation(full);
  std::filesystem::permissions(full.out, std::filesystem::perms::owner_all);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("Permission denied"), std::string::npos)
      << refused.error().message;
  EXPECT_EQ(std::filesystem::file_size(full.out), size);
}

TEST_F(Runner, OutputIsLockedAndMustBeAFile) {
  auto c = config("random", "locked.jsonl", 1);
  auto holder = AppendFile::open(c.out);  // another process writing it
  ASSERT_TRUE(holder.ok());
  auto refused = run_evaluation(c);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("another process"), std::string::npos)
      << refused.error().message;
  c.out = (*dir_).string();
  auto folder = run_evaluation(c);
  ASSERT_FALSE(folder.ok());
  EXPECT_NE(folder.error().message.find("is a folder"), std::string::npos)
      << folder.error().message;
}

TEST_F(Runner, RecordsOfARunCarryItsIdentity) {
  auto c = config("random", "identity.jsonl", 1);
  ASSERT_TRUE(run_evaluation(c).ok());
  auto records = read_results({c.out});
  ASSERT_TRUE(records.ok());
  const std::string text = *read_maybe_gzip(c.episodes_file);
  for (const auto& r : *records) EXPECT_EQ(r.run, run_id(c, text));
  auto shard = c;
  shard.shard_index = 1;
  shard.shard_count = 4;
  shard.workers = 3;
  EXPECT_EQ(run_id(shard, text), run_id(c, text));  // shards and workers: one run
  auto other = c;
  other.seed = 9;
  EXPECT_NE(run_id(other, text), run_id(c, text));
  EXPECT_NE(run_id(c, text + " "), run_id(c, text));  // another episode file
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

// episode_frame_key() is the key the runner resets each episode with: replaying
// a record's actions on an environment reset with it gives the detector's
// first sight the record holds (with detector noise, so the key matters).
// An agent trained on RoboTHOR's target set (as a DAT checkpoint trained on
// apartments says it is): it must never be handed a single room's 22 rows.
class RobothorOnlyAgent final : public Agent {
 public:
  void reset(const EpisodeSpec&) override {}
  Action act(const Observation&) override { return Action::Done; }
  std::string name() const override { return "robothor-only"; }
  std::string target_set() const override { return "robothor"; }
};

TEST_F(Runner, AnAgentOfAnotherTargetSetIsRefusedBeforeAnyEpisode) {
  register_agent_factory("robothor-only",
                         [](const std::string&) -> Expected<std::unique_ptr<Agent>> {
                           return std::unique_ptr<Agent>(new RobothorOnlyAgent);
                         });
  auto c = config("robothor-only:x", "robothor_only.jsonl", 2);
  auto summary = run_evaluation(c);
  ASSERT_FALSE(summary.ok());
  const std::string& m = summary.error().message;
  EXPECT_NE(m.find("robothor-only:x: was trained on the robothor target set but episode "),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("uses ai2thor (22 categories)"), std::string::npos) << m;
  EXPECT_FALSE(std::filesystem::exists(c.out));  // nothing started, nothing written
}

TEST_F(Runner, EpisodeFrameKeyReplaysTheRunnersDetections) {
  auto c = config("random", "keyed.jsonl", 2);
  c.environment.detector.miss_rate = 0.4f;
  c.environment.detector.false_positive_rate = 0.3f;
  c.environment.detector.false_positive_max_confidence = 0.9f;
  FinishedRun run;
  ASSERT_NO_FATAL_FAILURE(run_and_read(c, run));
  int differs_with_another_key = 0, lost = 0;
  for (const EpisodeRecord& r : run.records) {
    const Episode& e = run.episode(r.episode_id);
    auto env =
        open_live_environment(c.scenes_dir + "/" + e.scene_id, WorldOptions{}, run.environment);
    ASSERT_TRUE(env.ok()) << env.error().message;
    // The first sight and the first step after it without a sight.
    auto sight = [&](std::uint64_t key) {
      (*env)->reset(e.start, *target_category_index(e.object_category), key);
      std::pair<int, int> seen_lost{(*env)->truth().detector_sees ? 0 : -1, -1};
      for (std::size_t i = 0; i < r.actions.size(); ++i) {
        (*env)->step(*parse_action(r.actions[i]));
        const bool sees = (*env)->truth().detector_sees;
        const int step = static_cast<int>(i) + 1;
        if (seen_lost.first < 0 && sees) seen_lost.first = step;
        if (seen_lost.first >= 0 && seen_lost.first < step && seen_lost.second < 0 && !sees)
          seen_lost.second = step;
      }
      return seen_lost;
    };
    const auto replayed = sight(episode_frame_key(c.seed, e.episode_id));
    EXPECT_EQ(replayed.first, r.seen_step_detector) << r.episode_id;
    EXPECT_EQ(replayed.second, r.lost_step_detector) << r.episode_id;
    lost += r.lost_step_detector >= 0;
    differs_with_another_key +=
        sight(episode_frame_key(c.seed + 1, e.episode_id)).first != r.seen_step_detector;
  }
  EXPECT_GT(lost, 0) << "some episode must lose the target for the lost step to be tested";
  EXPECT_GT(differs_with_another_key, 0) << "the key must matter for this test to mean anything";
}

// run_episode as the videos call it: with an observer it gives the batch
// runner's record and sees the reset and every action in order; with the
// record's actions as its source and no agent it walks the same poses; an
// observer's error ends the episode with it.
TEST_F(Runner, RunEpisodeWithHooksGivesTheRunnersRecordAndSeesEveryStep) {
  auto c = config("random", "hooks.jsonl", 1);
  FinishedRun run;
  ASSERT_NO_FATAL_FAILURE(run_and_read(c, run));
  int checked = 0, longest = 0;
  for (const EpisodeRecord& want : run.records) {
    if (checked == 4) break;
    const Episode& e = run.episode(want.episode_id);
    auto env =
        open_live_environment(c.scenes_dir + "/" + e.scene_id, WorldOptions{}, run.environment);
    ASSERT_TRUE(env.ok()) << env.error().message;
    EpisodeSpec spec;
    spec.episode_id = e.episode_id;
    spec.scene_id = e.scene_id;
    spec.room_type = e.room_type;
    spec.target = *target_category_index(e.object_category);
    spec.target_name = e.object_category;
    spec.target_set = "ai2thor";
    spec.seed = c.seed;
    EpisodeSettings settings;
    settings.seed = c.seed;
    settings.limit = evaluation_step_limit(e.room_type);
    settings.protocol = c.protocol;
    settings.run = want.run;
    auto agent = make_agent("random");
    ASSERT_TRUE(agent.ok());

    std::vector<int> steps;
    EpisodeHooks hooks;
    hooks.observe = [&](const EpisodeStep& at) -> Expected<bool> {
      steps.push_back(at.step);
      EXPECT_EQ(at.action != nullptr, at.step > 0);
      EXPECT_NE(at.observation, nullptr);
      EXPECT_EQ(at.record->actions.size(), std::size_t(at.step));
      EXPECT_EQ(at.record->poses.size(), std::size_t(at.step + 1));
      EXPECT_EQ(at.record->poses.back(), state_key((*env)->pose(), c.protocol));
      if (at.action) {
        EXPECT_EQ(at.record->actions.back(), action_name(*at.action));
      }
      return true;
    };
    auto got = run_episode(**env, agent->get(), e, spec, settings, hooks);
    ASSERT_TRUE(got.ok()) << got.error().message;
    EXPECT_EQ(record_to_json_line(*got), record_to_json_line(want)) << e.episode_id;
    ASSERT_EQ(steps.size(), std::size_t(want.length + 1));
    for (std::size_t i = 0; i < steps.size(); ++i) EXPECT_EQ(steps[i], int(i));

    EpisodeHooks replay;
    replay.action = [&](int step) { return *parse_action(want.actions[std::size_t(step)]); };
    settings.limit = want.length;
    auto replayed = run_episode(**env, nullptr, e, spec, settings, replay);
    ASSERT_TRUE(replayed.ok()) << replayed.error().message;
    EXPECT_EQ(replayed->poses, want.poses);
    EXPECT_EQ(replayed->actions, want.actions);
    EXPECT_EQ(replayed->seen_step_detector, want.seen_step_detector);
    EXPECT_EQ(replayed->lost_step_detector, want.lost_step_detector);
    EXPECT_EQ(replayed->success, want.success);
    EXPECT_EQ(replayed->agent, "");  // no agent played it

    if (want.length >= 3) {
      int calls = 0;
      EpisodeHooks failing;
      failing.observe = [&](const EpisodeStep& at) -> Expected<bool> {
        ++calls;
        if (at.step == 2) return make_error("hook", "stop at step 2");
        return true;
      };
      auto stopped = run_episode(**env, agent->get(), e, spec, settings, failing);
      ASSERT_FALSE(stopped.ok());
      EXPECT_EQ(stopped.error().message, "hook: stop at step 2");
      EXPECT_EQ(calls, 3);
    }
    longest = std::max(longest, want.length);
    ++checked;
  }
  EXPECT_EQ(checked, 4);
  EXPECT_GE(longest, 3) << "some episode must be long enough for the failing observer";
  auto env = open_live_environment(c.scenes_dir + "/" + run.episodes.front().scene_id,
                                   WorldOptions{}, run.environment);
  ASSERT_TRUE(env.ok());
  auto neither =
      run_episode(**env, nullptr, run.episodes.front(), EpisodeSpec{}, EpisodeSettings{});
  ASSERT_FALSE(neither.ok());
  EXPECT_NE(neither.error().message.find("needs an agent or an action source"), std::string::npos);
}

}  // namespace
}  // namespace datnav
