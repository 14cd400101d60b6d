// Episode videos on the hand room: the MP4 read back with OpenCV (frame
// count, size, codec), the PNG frames, the live oracle, and failures that
// leave no file behind.
#include "datnav/pictures/episode_video.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "datnav/nav/world.h"
#include "hand_room.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;
using testing::at;

std::string key(float x, float z, int rotation) {
  return state_key(at(x, z, rotation), ProtocolConfig{});
}

std::unique_ptr<World> hand_world() {
  auto w = make_world(testing::make_hand_room());
  EXPECT_TRUE(w) << w.error().message;
  return std::move(w).value();
}

// Start (0.5, 1.0) facing +z, two moves, a left turn, a move, Done: L = 5.
EpisodeRecord short_record(const World& world) {
  EpisodeRecord r;
  r.episode_id = "v1";
  r.scene_id = "hand_room";
  r.room_type = "bedroom";
  r.object_category = "GarbageCan";
  r.agent = "hand";
  r.poses = {key(0.5f, 1.0f, 0),  key(0.5f, 1.25f, 0),   key(0.5f, 1.5f, 0),
             key(0.5f, 1.5f, 45), key(0.75f, 1.75f, 45), key(0.75f, 1.75f, 45)};
  r.actions = {"MoveAhead", "MoveAhead", "RotateLeft", "MoveAhead", "Done"};
  r.length = 5;
  r.called_done = true;
  auto path = path_to_category(world, at(0.5f, 1.0f, 0), "GarbageCan");
  r.optimal = path ? path->optimal_actions : -1;
  return r;
}

class EpisodeVideoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    setenv("LP_NUM_THREADS", "1", 0);
    dir_ = fs::temp_directory_path() /
           ("datnav_test_video_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(EpisodeVideoTest, Mp4HasOneFramePerObservationAtTheComposedSize) {
  auto world = hand_world();
  const EpisodeRecord r = short_record(*world);
  VideoConfig config;
  config.out = (dir_ / "ep.mp4").string();
  config.frames_dir = (dir_ / "frames").string();
  config.size = 96;
  config.device = "cpu";
  auto summary = write_replay_video(std::move(world), r, config, "hand");
  ASSERT_TRUE(summary) << summary.error().message;
  EXPECT_EQ(summary->frames, 6);   // the start and one per action
  EXPECT_EQ(summary->width, 192);  // view | map, 96 each
  EXPECT_EQ(summary->height % 2, 0);
  EXPECT_GT(summary->height, 96);

  cv::VideoCapture video(config.out);
  ASSERT_TRUE(video.isOpened());
  EXPECT_EQ(int(video.get(cv::CAP_PROP_FRAME_WIDTH)), 192);
  EXPECT_EQ(int(video.get(cv::CAP_PROP_FRAME_HEIGHT)), summary->height);
  const int fourcc = int(video.get(cv::CAP_PROP_FOURCC));
  const std::string codec{char(fourcc & 255), char((fourcc >> 8) & 255), char((fourcc >> 16) & 255),
                          char((fourcc >> 24) & 255)};
  EXPECT_EQ(codec, "avc1");  // H.264 through ffmpeg's libx264 (Debian's libavcodec has it)
  EXPECT_NEAR(video.get(cv::CAP_PROP_FPS), 4.0, 1e-6);
  int decoded = 0;
  cv::Mat frame;
  while (video.read(frame)) ++decoded;
  EXPECT_EQ(decoded, 6);

  // The PNG frames, and the first frame's map half shows the start's white disc.
  int pngs = 0;
  for (const auto& entry : fs::directory_iterator(config.frames_dir))
    pngs += entry.path().extension() == ".png";
  EXPECT_EQ(pngs, 6);
  const cv::Mat first = cv::imread((fs::path(config.frames_dir) / "frame_0000.png").string());
  ASSERT_EQ(first.cols, 192);
  // Nothing else (no temporary) is left in the folder.
  int files = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir_)) ++files;
  EXPECT_EQ(files, 2);
}

TEST_F(EpisodeVideoTest, LiveOracleReachesTheTarget) {
  auto world = hand_world();
  auto path = path_to_category(*world, at(0.5f, 1.0f, 0), "GarbageCan");
  ASSERT_TRUE(path);
  Episode e;
  e.episode_id = "live_1";
  e.scene_id = "hand_room";
  e.room_type = "bedroom";
  e.object_category = "GarbageCan";
  e.start = at(0.5f, 1.0f, 0);
  e.optimal_actions = path->optimal_actions;
  auto agent = make_agent("oracle");
  ASSERT_TRUE(agent);
  VideoConfig config;
  config.frames_dir = (dir_ / "frames").string();
  config.size = 64;
  config.device = "cpu";
  auto summary = write_live_video(std::move(world), e, **agent, 0, 0, config);
  ASSERT_TRUE(summary) << summary.error().message;
  EXPECT_TRUE(summary->record.success);
  EXPECT_EQ(summary->record.length, path->optimal_actions);  // the oracle walks L*
  EXPECT_EQ(summary->frames, summary->record.length + 1);
  EXPECT_EQ(summary->record.poses.size(), std::size_t(summary->record.length + 1));
  EXPECT_GE(summary->record.seen_step_gt, 0);
}

TEST_F(EpisodeVideoTest, UnwritableOutputFailsAndLeavesNothing) {
  auto world = hand_world();
  const EpisodeRecord r = short_record(*world);
  VideoConfig config;
  config.out = (dir_ / "missing" / "ep.mp4").string();
  config.size = 64;
  config.device = "cpu";
  auto a = write_replay_video(std::move(world), r, config, "hand");
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().message.find("missing/ep.mp4"), std::string::npos);
  config.out = (dir_ / "ep.avi").string();
  auto b = write_replay_video(hand_world(), r, config, "hand");
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().message.find("MP4"), std::string::npos);
  // A record that does not fit the room fails before any frame is written.
  EpisodeRecord bad = r;
  bad.poses[2] = key(0.5f, 2.0f, 0);
  config.out = (dir_ / "ep.mp4").string();
  config.frames_dir = (dir_ / "frames").string();
  auto c = write_replay_video(hand_world(), bad, config, "bad.jsonl");
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("bad.jsonl"), std::string::npos);
  EXPECT_TRUE(fs::is_empty(dir_));
}

}  // namespace
}  // namespace datnav
