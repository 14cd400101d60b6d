#include "datnav/dat/dat_agent.h"

#include <gtest/gtest.h>

#include <filesystem>
#include "test_files.h"

namespace datnav::dat {
namespace {

class DatAgentTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::temp_folder();
    checkpoint_ = (dir_ / "cpu.pt").string();
    auto config = variant_config("cpu", "dat");
    ASSERT_TRUE(config.ok());
    auto model = DatModel::create(*config, 3);
    ASSERT_TRUE(model.ok());
    ASSERT_TRUE(model->save(checkpoint_).ok());
    rgb_.assign(60 * 40 * 3, 128);
    for (std::size_t i = 0; i < rgb_.size(); i += 7) rgb_[i] = 20;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  Observation observation(int step, float target_confidence, float x, float z) const {
    Observation o;
    o.step = step;
    o.width = 60;
    o.height = 40;
    o.rgb = &rgb_;
    o.target = 4;
    o.target_name = "Chair";
    o.pose = {x, z, 45 * step, 0};
    o.detections.resize(22);  // the ai2thor set's rows, as a single room gives
    auto& t = o.detections[4];
    t.present = target_confidence > 0;
    t.confidence = target_confidence;
    t.box = {6, 4, 30, 20};
    auto& other = o.detections[10];
    other.present = true;
    other.confidence = 0.9f;
    other.box = {0, 0, 60, 40};
    return o;
  }

  EpisodeSpec episode() const {
    EpisodeSpec e;
    e.episode_id = "kitchen_1_0";
    e.target = 4;
    e.target_name = "Chair";
    e.seed = 7;
    return e;
  }

  std::filesystem::path dir_;
  std::string checkpoint_;
  std::vector<std::uint8_t> rgb_;
};

TEST_F(DatAgentTest, LoadsActsAndIsReproducible) {
  auto a = make_dat_agent(checkpoint_);
  auto b = make_dat_agent(checkpoint_);
  ASSERT_TRUE(a.ok()) << a.error().message;
  ASSERT_TRUE(b.ok());
  EXPECT_EQ((*a)->name(), "dat:" + checkpoint_);
  EXPECT_TRUE((*a)->needs_images());
  (*a)->reset(episode());
  (*b)->reset(episode());
  std::vector<Action> first, second;
  for (int t = 0; t < 8; ++t) {
    first.push_back((*a)->act(observation(t, t >= 3 ? 0.8f : 0.1f, 0.25f * t, 0)));
    second.push_back((*b)->act(observation(t, t >= 3 ? 0.8f : 0.1f, 0.25f * t, 0)));
  }
  EXPECT_EQ(first, second);
  // Same episode again after reset: the same actions.
  (*a)->reset(episode());
  for (int t = 0; t < 8; ++t) {
    EXPECT_EQ((*a)->act(observation(t, t >= 3 ? 0.8f : 0.1f, 0.25f * t, 0)), first[t]) << t;
  }
}

TEST_F(DatAgentTest, AnUnknownOrMisShapedImageEncoderIsRefused) {
  auto unknown = make_dat_agent(checkpoint_, {.image_encoder = "resnet-from-nowhere"});
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.error().message.find("resnet-from-nowhere"), std::string::npos);
  EXPECT_NE(unknown.error().message.find("cpu.pt"), std::string::npos);
  EXPECT_FALSE(make_image_encoder("cell-colour", 0, 7).ok());
  auto encoder = make_image_encoder("cell-colour", 16, 3);
  ASSERT_TRUE(encoder.ok());
  EXPECT_EQ((*encoder)->encode(rgb_.data(), 60, 40).size(), 16u * 3 * 3);
  EXPECT_EQ((*encoder)->spec(), "cell-colour");
}

TEST_F(DatAgentTest, BuildsInputsAndTheTomgFromObservations) {
  auto model = DatModel::load(checkpoint_);
  ASSERT_TRUE(model.ok());
  const DatConfig config = model->config();
  auto encoder = make_image_encoder("cell-colour", config.image_channels, config.image_grid);
  ASSERT_TRUE(encoder.ok());
  DatAgent agent(std::move(model).value(), std::move(encoder).value(), "dat",
                 {.greedy = true, .image_encoder = ""});
  agent.reset(episode());
  agent.act(observation(0, 0.3f, 0, 0));  // below cf: no node
  EXPECT_EQ(agent.memory().visited().size(), 0u);
  EXPECT_EQ(agent.last_input().tomg_valid, 0);
  for (float v : agent.last_output().navigation) EXPECT_EQ(v, 0.0f);
  const Action step1 = agent.act(observation(1, 0.9f, 0.5f, 0.25f));
  ASSERT_EQ(agent.memory().visited().size(), 1u);
  const auto& node = agent.memory().visited()[0];
  EXPECT_FLOAT_EQ(node.box[0], 0.1f);  // 6 / 60
  EXPECT_FLOAT_EQ(node.box[3], 0.5f);  // 20 / 40
  EXPECT_FLOAT_EQ(node.x, 0.5f);
  EXPECT_FLOAT_EQ(node.z, 0.25f);  // z, not the agent's height
  EXPECT_FLOAT_EQ(node.rotation, 45.0f);
  agent.act(observation(2, 0.0f, 1.0f, 0.25f));
  const auto& in = agent.last_input();
  EXPECT_EQ(in.tomg_valid, 1);
  EXPECT_FLOAT_EQ(in.tomg[5], -0.5f);  // egocentric x: 0.5 - 1.0
  EXPECT_EQ(in.previous_action, static_cast<int>(step1));
  const int row = config.object_dim(), a = config.object_appearance;
  EXPECT_FLOAT_EQ(in.objects[4 * row + a + 5], 1.0f);  // target indicator
  EXPECT_FLOAT_EQ(in.objects[10 * row + a + 5], 0.0f);
  EXPECT_FLOAT_EQ(in.objects[10 * row + a + 4], 0.9f);  // confidence
  EXPECT_FLOAT_EQ(in.objects[10 * row + a + 2], 1.0f);  // x1 / width
  EXPECT_EQ(in.image.size(), static_cast<std::size_t>(config.image_dim()));
  agent.reset(episode());
  EXPECT_EQ(agent.memory().visited().size(), 0u);
}

TEST_F(DatAgentTest, BadCheckpointIsRefused) {
  auto missing = make_dat_agent((dir_ / "missing.pt").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("missing.pt"), std::string::npos);
}

}  // namespace
}  // namespace datnav::dat
