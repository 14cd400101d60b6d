// The training session of `datnav train` (training_session.h): its checks,
// the defaults it fills in, and a tiny live run end to end.
#include "datnav/experiments/training_session.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "datnav/agent/agent.h"
#include "datnav/dat/dat_agent.h"
#include "datnav/scenes/primitive_room.h"
#include "test_files.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;

class TrainingSessionTest : public ::testing::Test {
 protected:
  // Validation runs the checkpoint as a `dat:` agent: registered as the CLI does.
  static void SetUpTestSuite() {
    register_agent_factory(
        "dat",
        AgentFactoryWithOptions([](const std::string& checkpoint, const AgentOptions& options) {
          return dat::make_dat_agent(checkpoint, {.greedy = !options.sample, .image_encoder = ""});
        }));
  }
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("datnav_training_session_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "lib");
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  // The default primitive room as lib/NAME (floorplan from the name's number:
  // 1-20 train, 21-25 val) of `room_type`.
  void add_room(const std::string& name, const std::string& room_type) {
    Scene scene = scenes::make_primitive_room();
    scene.room_type = room_type;
    auto written = scenes::write_scene_folder(scene, (dir_ / "lib" / name).string());
    ASSERT_TRUE(written.ok()) << written.error().message;
  }
  TrainingSession session() const {
    TrainingSession s;
    s.scenes = (dir_ / "lib").string();
    s.out = (dir_ / "run").string();
    s.size = 32;
    s.device = "cpu";
    s.config.envs = 2;
    s.config.rollout_steps = 4;
    s.config.imitation_updates = 2;
    s.config.imitation_batch = 4;
    s.config.actor_critic_updates = 2;
    s.config.validate_every = 0;
    s.config.log_every = 1;
    s.val_per_type = 1;
    return s;
  }
  fs::path dir_;
};

TEST_F(TrainingSessionTest, AVariantWithoutPretrainRefusesImitationUpdatesGiven) {
  add_room("living_room_01", "living_room");
  TrainingSession s = session();
  s.config.variant = "ablation-2";  // Associate, no Pretrain
  s.given.imitation_updates = true;
  auto result = run_training_session(s, {});
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.error().message.find("--imitation-updates: ablation-2 has no Pretrain"),
            std::string::npos)
      << result.error().message;
  EXPECT_FALSE(fs::exists(dir_ / "run"));  // refused before anything is written
}

TEST_F(TrainingSessionTest, AnUnknownVariantOrDetectorIsAnError) {
  add_room("living_room_01", "living_room");
  TrainingSession s = session();
  s.config.variant = "ablation-12";
  auto bad_variant = run_training_session(s, {});
  ASSERT_FALSE(bad_variant.ok());
  EXPECT_NE(bad_variant.error().message.find("ablation-12"), std::string::npos);
  s = session();
  s.detector = "telepathic";
  auto bad_detector = run_training_session(s, {});
  ASSERT_FALSE(bad_detector.ok());
  EXPECT_NE(bad_detector.error().message.find("telepathic"), std::string::npos)
      << bad_detector.error().message;
}

TEST_F(TrainingSessionTest, ALibraryWithoutATrainSplitIsRefusedByName) {
  add_room("living_room_21", "living_room");  // val only
  auto result = run_training_session(session(), {});
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.error().message,
            (dir_ / "lib").string() + ": no scene of the train split (floorplans 1-20)");
}

TEST_F(TrainingSessionTest, ATrainSplitMixingTargetSetsIsRefused) {
  add_room("living_room_01", "living_room");
  add_room("apartment_02", "apartment");
  auto result = run_training_session(session(), {});
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.error().message.find("the train split mixes target sets (robothor and "
                                        "ai2thor, from living_room_01)"),
            std::string::npos)
      << result.error().message;
}

TEST_F(TrainingSessionTest, ATinyLiveRunDrawsValidationOnceAndFillsPpoDefaults) {
  add_room("living_room_01", "living_room");
  add_room("living_room_21", "living_room");
  TrainingSession s = session();
  s.config.optimiser.learning_rate = 0.5f;  // not "given": PPO's 1e-3 replaces it
  s.config.optimiser.max_grad_norm = 7.0f;
  s.given.max_grad_norm = true;  // given: kept
  std::vector<std::string> notices;
  int starts = 0;
  std::size_t notices_at_start = 0;
  TrainingCallbacks callbacks;
  callbacks.notice = [&](const std::string& line) { notices.push_back(line); };
  callbacks.starting = [&] {
    ++starts;
    notices_at_start = notices.size();
  };
  int progress_rows = 0;
  callbacks.progress = [&](const dat::TrainProgress&) { ++progress_rows; };
  auto result = run_training_session(s, callbacks);
  ASSERT_TRUE(result.ok()) << result.error().message;
  EXPECT_FALSE(result->stopped);
  EXPECT_EQ(result->updates, 4);  // 2 imitation + 2 actor-critic
  EXPECT_GE(result->last_validation_sr, 0.0f);
  EXPECT_EQ(starts, 1);
  EXPECT_EQ(notices_at_start, 0u);
  ASSERT_EQ(notices.size(), 1u);
  EXPECT_EQ(notices[0], "training cpu/dat on 1 scenes with 2 environments -> " + s.out);
  EXPECT_GE(progress_rows, 4);
  const fs::path val_file = dir_ / "run" / "val_episodes.json.gz";
  ASSERT_TRUE(fs::exists(val_file));
  EXPECT_TRUE(fs::exists(dir_ / "run" / "checkpoint.pt"));
  const std::string train_txt = testing::file_text(dir_ / "run" / "train.txt");
  EXPECT_NE(train_txt.find("\nlearning_rate=0.001\n"), std::string::npos) << train_txt;
  EXPECT_NE(train_txt.find("\ngae_lambda=0.95\n"), std::string::npos);
  EXPECT_NE(train_txt.find("\nmax_grad_norm=7\n"), std::string::npos);
  EXPECT_NE(train_txt.find("\nscenes=1\n"), std::string::npos);

  // A second run in another folder on that episode file draws none of its own.
  TrainingSession again = session();
  again.out = (dir_ / "run2").string();
  again.val_episodes = val_file.string();
  auto second = run_training_session(again, {});
  ASSERT_TRUE(second.ok()) << second.error().message;
  EXPECT_FALSE(fs::exists(dir_ / "run2" / "val_episodes.json.gz"));
  EXPECT_TRUE(fs::exists(dir_ / "run2" / "val"));  // its validation records

  // No val scene and no episodes: no validation, said once.
  fs::remove_all(dir_ / "lib" / "living_room_21");
  TrainingSession blind = session();
  blind.out = (dir_ / "run3").string();
  std::vector<std::string> lines;
  TrainingCallbacks quiet;
  quiet.notice = [&](const std::string& line) { lines.push_back(line); };
  auto third = run_training_session(blind, quiet);
  ASSERT_TRUE(third.ok()) << third.error().message;
  EXPECT_LT(third->last_validation_sr, 0.0f);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0], "datnav: no validation (no val-split scene in " + blind.scenes +
                          " or --val-per-type 0)");
}

}  // namespace
}  // namespace datnav
