// TorchScriptAgent (torchscript_agent.h): the documented inputs reach a module
// written by Python at test time, reset() and argmax follow the contract, and
// bad files are refused with one message naming them.
#include "datnav/dat/torchscript_agent.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "datnav/env/environment.h"
#include "datnav/nav/world.h"
#include "datnav/scenes/primitive_room.h"
#include "test_files.h"

namespace datnav::dat {
namespace {

namespace fs = std::filesystem;

fs::path agent_fixtures() {
  const auto dir = testing::temp_folder();
  const std::string command = "/usr/bin/python3 " DATNAV_SOURCE_DIR
                              "/tests/agent/make_torchscript_fixtures.py agent " +
                              dir.string();
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
  return dir;
}

std::unique_ptr<TorchScriptAgent> load(const fs::path& file) {
  auto agent = TorchScriptAgent::load(file.string());
  EXPECT_TRUE(agent) << agent.error().message;
  return agent ? std::move(agent).value() : nullptr;
}

std::string load_error(const fs::path& file) {
  auto agent = TorchScriptAgent::load(file.string());
  return agent ? std::string("<accepted>") : agent.error().message;
}

EpisodeSpec episode(int target) {
  EpisodeSpec e;
  e.episode_id = "e0";
  e.target = target;
  return e;
}

TEST(TorchScriptAgent, TheInputsArriveAsDocumented) {
  const auto dir = agent_fixtures();
  auto agent = load(dir / "probe.pt");
  ASSERT_TRUE(agent);
  EXPECT_EQ(agent->name(), "torchscript:" + (dir / "probe.pt").string());
  EXPECT_TRUE(agent->needs_images());

  const int W = 40, H = 30;
  std::vector<std::uint8_t> rgb(W * H * 3, 0);
  rgb[(0 * W + 1) * 3 + 0] = 51;         // R of row 0, column 1: 0.2
  rgb[((H - 1) * W + 0) * 3 + 2] = 255;  // B of row H-1, column 0: 1.0
  Observation obs;
  obs.width = W;
  obs.height = H;
  obs.rgb = &rgb;
  obs.target = 7;             // FloorLamp
  obs.detections.resize(22);  // the ai2thor set's rows, as a single room gives
  obs.detections[7].present = true;
  obs.detections[7].confidence = 0.5f;
  obs.detections[7].box = {4, 3, 20, 15};  // -> 0.1, 0.1, 0.5, 0.5
  obs.pose = {0.25f, -0.5f, 45, 30};

  agent->reset(episode(7));
  agent->act(obs);
  const auto first = agent->last_logits();
  ASSERT_EQ(first.size(), 6u);
  EXPECT_NEAR(first[0], 0.2f + 10 * 1.0f, 1e-5);
  EXPECT_NEAR(first[1], 0.1f + 10 * 0.5f + 100 * 0.5f + 1000 * 1.0f, 1e-3);
  EXPECT_NEAR(first[2], 0.25f + 100 * -0.5f, 1e-4);
  EXPECT_NEAR(first[3], 45 + 1000 * 30, 1e-3);
  EXPECT_FLOAT_EQ(first[4], -1 + 100 * 7);            // no previous action at the first step
  EXPECT_FLOAT_EQ(first[5], 1 + 10 * H + 10000 * W);  // absent rows are all zero
  // The argmax of those logits is Done (index 5); the next step sees it.
  agent->act(obs);
  EXPECT_FLOAT_EQ(agent->last_logits()[4], 5 + 100 * 7);
  EXPECT_FLOAT_EQ(agent->last_logits()[5], 2 + 10 * H + 10000 * W);
  // reset() restarts the module's own step counter.
  agent->reset(episode(7));
  agent->act(obs);
  EXPECT_FLOAT_EQ(agent->last_logits()[5], 1 + 10 * H + 10000 * W);
  EXPECT_EQ(agent->last_error(), "");
}

TEST(TorchScriptAgent, ActsOnTheArgmaxAndResetsTheModuleEachEpisode) {
  const auto dir = agent_fixtures();
  auto agent = load(dir / "two_steps.pt");
  ASSERT_TRUE(agent);
  const std::vector<std::uint8_t> rgb(8 * 8 * 3, 128);
  Observation obs;
  obs.width = obs.height = 8;
  obs.rgb = &rgb;
  obs.target = 0;
  for (int run = 0; run < 2; ++run) {
    agent->reset(episode(0));
    EXPECT_EQ(agent->act(obs), Action::MoveAhead);
    EXPECT_EQ(agent->act(obs), Action::MoveAhead);
    EXPECT_EQ(agent->act(obs), Action::Done);
  }
}

TEST(TorchScriptAgent, BadFilesAreRefusedWithOneMessage) {
  const auto dir = agent_fixtures();
  auto message = load_error(dir / "missing.pt");
  EXPECT_NE(message.find("missing.pt: TorchScript agent file not found"), std::string::npos)
      << message;
  testing::write_file(dir / "text.pt", "not a module\n");
  message = load_error(dir / "text.pt");
  EXPECT_NE(message.find((dir / "text.pt").string() + ": not a TorchScript module"),
            std::string::npos)
      << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  // A TorchScript image encoder is not an agent: its forward takes one input.
  const std::string command = "/usr/bin/python3 " DATNAV_SOURCE_DIR
                              "/tests/agent/make_torchscript_fixtures.py encoder " +
                              dir.string();
  ASSERT_EQ(std::system(command.c_str()), 0);
  message = load_error(dir / "encoder.pt");
  EXPECT_NE(message.find((dir / "encoder.pt").string() + ": TorchScript agent forward fails"),
            std::string::npos)
      << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

TEST(TorchScriptAgent, RunsAnEpisodeOnRenderedObservations) {
  const auto dir = agent_fixtures();
  auto world = make_world(scenes::make_primitive_room());
  ASSERT_TRUE(world) << world.error().message;
  const AgentPose start = (*world)->graph.pose(0);
  auto env = Environment::create(std::move(world).value(), EnvironmentConfig{});
  ASSERT_TRUE(env) << env.error().message;
  for (const char* file : {"two_steps.pt", "probe.pt"}) {
    auto agent = load(dir / file);
    ASSERT_TRUE(agent);
    agent->reset(episode(3));
    const Observation* obs = &env->reset(start, 3, 0);
    ASSERT_EQ(obs->width, 300);
    std::vector<Action> actions;
    while (actions.size() < 10) {
      actions.push_back(agent->act(*obs));
      if (actions.back() == Action::Done) break;
      obs = &env->step(actions.back());
    }
    EXPECT_EQ(agent->last_error(), "") << file;
    if (std::string(file) == "two_steps.pt") {
      EXPECT_EQ(actions, (std::vector<Action>{Action::MoveAhead, Action::MoveAhead, Action::Done}));
    } else {
      // Its logit 5 is the largest, so it calls Done at once; the inputs were a
      // 300 x 300 image, absent detector rows all zero, target 3, no previous action.
      ASSERT_EQ(actions, std::vector<Action>{Action::Done});
      ASSERT_EQ(agent->last_logits().size(), 6u);
      EXPECT_FLOAT_EQ(agent->last_logits()[5], 1 + 10 * 300 + 10000 * 300);
      EXPECT_FLOAT_EQ(agent->last_logits()[4], -1 + 100 * 3);
      EXPECT_FLOAT_EQ(agent->last_logits()[2], 0.0f);  // pose x + 100 z at the start
    }
  }
}

TEST(TorchScriptAgent, TheFactoryOfTheCliBuildsIt) {
  const auto dir = agent_fixtures();
  auto agent = make_torchscript_agent((dir / "two_steps.pt").string());
  ASSERT_TRUE(agent) << agent.error().message;
  EXPECT_EQ((*agent)->name(), "torchscript:" + (dir / "two_steps.pt").string());
  EXPECT_FALSE(make_torchscript_agent((dir / "none.pt").string()));
}

}  // namespace
}  // namespace datnav::dat
