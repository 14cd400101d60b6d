#include "datnav/dat/training.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "datnav/base/categories.h"
#include "datnav/dat/torch_info.h"
#include "datnav/nav/world.h"
#include "hand_room.h"
#include "test_files.h"

namespace datnav::dat {
namespace {

// Rows of the default (ai2thor) target set, which these models use.
constexpr int kCategories22 = 22;

namespace fs = std::filesystem;

EnvironmentConfig hand_env_config() {
  EnvironmentConfig config;
  config.render = true;
  config.render_config.set_image_size(48);
  config.detector.seed = 3;
  return config;
}

// Every scene name opens the hand room (bedroom: its one target is the GarbageCan).
EnvironmentOpener hand_room_opener(int* opened = nullptr) {
  return [opened](const std::string&) -> Expected<std::unique_ptr<EnvironmentInterface>> {
    if (opened) ++*opened;
    auto world = make_world(testing::make_hand_room());
    if (!world) return world.error();
    auto env = Environment::create(std::move(world).value(), hand_env_config());
    if (!env) return env.error();
    return std::unique_ptr<EnvironmentInterface>(
        std::make_unique<Environment>(std::move(env).value()));
  };
}

TrainConfig small_config() {
  TrainConfig c;
  c.seed = 5;
  c.envs = 2;
  c.rollout_steps = 6;
  c.episode_steps = 5;
  c.imitation_updates = 12;
  c.imitation_batch = 12;
  c.actor_critic_updates = 4;
  c.scene_switch_updates = 3;
  c.checkpoint_every = 4;
  c.validate_every = 8;
  c.log_every = 1;
  c.optimiser.learning_rate = 1e-3f;
  c.environment = hand_env_config();
  return c;
}

struct LogRow {
  long long update;
  std::string phase;
  double loss;
  std::string without_timing;  // the row without steps_per_second and elapsed_s
};

std::vector<LogRow> read_log(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::vector<LogRow> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream s(line);
    std::string cell;
    while (std::getline(s, cell, ',')) cells.push_back(cell);
    EXPECT_EQ(cells.size(), 14u) << line;
    if (cells.size() != 14u) continue;
    LogRow row{std::stoll(cells[0]), cells[1], std::stod(cells[2]), ""};
    for (int i = 0; i < 12; ++i) row.without_timing += cells[i] + ",";
    rows.push_back(row);
  }
  return rows;
}

std::string slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(DatTraining, ExpertActionFollowsAShortestPath) {
  auto world = make_world(testing::make_hand_room());
  ASSERT_TRUE(world.ok());
  EnvironmentConfig config;
  config.render = false;
  auto env = Environment::create(std::move(world).value(), config);
  ASSERT_TRUE(env.ok());
  const auto& goal = env->goal_states("GarbageCan");
  const auto& graph = env->world().graph;
  const auto distance = distances_to_goal(graph, goal);
  int checked = 0;
  for (int s = 0; s < graph.state_count(); s += 37) {
    // The forward BFS (an independent search) gives the same number of moves.
    const auto path = shortest_path(graph, s, goal);
    ASSERT_TRUE(path.found);
    ASSERT_EQ(path.optimal_actions - 1, distance[static_cast<std::size_t>(s)]) << s;
    int state = s, moves = 0;
    while (true) {
      const int a = expert_action(*env, distance, state);
      ASSERT_GE(a, 0);
      if (a == static_cast<int>(Action::Done)) break;
      const int next = graph.next(state, static_cast<Action>(a));
      ASSERT_NE(next, state) << "the expert never collides";
      state = next;
      ASSERT_LE(++moves, distance[static_cast<std::size_t>(s)]);
    }
    EXPECT_EQ(moves, distance[static_cast<std::size_t>(s)]);
    EXPECT_TRUE(goal[static_cast<std::size_t>(state)]);
    ++checked;
  }
  EXPECT_GT(checked, 80);
  // A state from which the goal is unreachable has no expert action.
  std::vector<int> unreachable(distance.size(), -1);
  EXPECT_EQ(expert_action(*env, unreachable, 0), -1);
}

TEST(DatTraining, ImitationLowersTheLossAndTheRunWritesItsFiles) {
  const auto dir = testing::temp_folder();
  int validations = 0;
  std::vector<std::int64_t> validated_at;
  Validator validate = [&](const std::string& checkpoint, std::int64_t update) -> Expected<float> {
    EXPECT_TRUE(fs::exists(checkpoint));
    ++validations;
    validated_at.push_back(update);
    if (update == 50) fs::copy_file(checkpoint, dir / "at_50.pt");
    return update == 50 ? 0.5f : 0.25f;  // the best is the one at update 50, not the last
  };
  TrainConfig config = small_config();
  config.imitation_updates = 100;
  config.actor_critic_updates = 2;
  config.validate_every = 25;
  auto result =
      train({"a", "b"}, dir.string(), config, false, hand_room_opener(), validate, nullptr, {});
  ASSERT_TRUE(result.ok()) << result.error().message;
  EXPECT_EQ(result->updates, 102);
  EXPECT_FALSE(result->stopped);
  EXPECT_TRUE(fs::exists(dir / "checkpoint.pt"));
  EXPECT_TRUE(fs::exists(dir / "best.pt"));
  EXPECT_EQ(validated_at, (std::vector<std::int64_t>{25, 50, 75, 100, 102}));
  EXPECT_FLOAT_EQ(result->last_validation_sr, 0.25f);
  EXPECT_EQ(slurp(dir / "best.txt"), "0.5 50\n");
  // best.pt is the checkpoint validated at update 50, byte for byte, not the last one.
  EXPECT_EQ(slurp(dir / "best.pt"), slurp(dir / "at_50.pt"));
  EXPECT_NE(slurp(dir / "best.pt"), slurp(dir / "checkpoint.pt"));
  // The checkpoint is a model checkpoint too (what `--agent dat:` loads).
  auto model = DatModel::load((dir / "checkpoint.pt").string());
  ASSERT_TRUE(model.ok()) << model.error().message;
  EXPECT_EQ(model->config().preset, "cpu");
  // config.txt: the model's text, then the schedule, which reads back as the model.
  const std::string config_txt = slurp(dir / "config.txt");
  EXPECT_EQ(config_txt, config_to_text(model->config()) + train_config_to_text(config));
  EXPECT_NE(train_config_to_text(config).find("actor_critic_updates=2\n"), std::string::npos);
  auto read_back = run_config_from_text(config_txt);
  ASSERT_TRUE(read_back.ok()) << read_back.error().message;
  EXPECT_EQ(config_to_text(*read_back), config_to_text(model->config()));

  const auto rows = read_log(dir / "log.csv");
  ASSERT_EQ(rows.size(), 102u);
  double first = 0, last = 0;
  for (int i = 0; i < 10; ++i) first += rows[static_cast<std::size_t>(i)].loss / 10;
  for (int i = 90; i < 100; ++i) last += rows[static_cast<std::size_t>(i)].loss / 10;
  EXPECT_LT(last, 0.8 * first) << first << " -> " << last;
  EXPECT_EQ(rows[99].phase, "imitation");
  EXPECT_EQ(rows[100].phase, "actor-critic");
}

TEST(DatTraining, StopAndResumeContinueExactly) {
  const auto straight = testing::temp_folder() / "straight";
  const auto interrupted = testing::temp_folder() / "interrupted";
  const TrainConfig config = small_config();
  int opened = 0;
  auto a = train({"a", "b", "c"}, straight.string(), config, false, hand_room_opener(&opened), {},
                 nullptr, {});
  ASSERT_TRUE(a.ok()) << a.error().message;
  EXPECT_GE(opened, 2);

  // Stop after update 7 (mid-way between checkpoints, and before the
  // actor-critic phase), then after update 14 (inside it), resuming each time.
  std::atomic<bool> stop{false};
  auto stop_at = [&](std::int64_t at) {
    return [&stop, at](const TrainProgress& p) {
      if (p.update == at) stop = true;
    };
  };
  auto b = train({"a", "b", "c"}, interrupted.string(), config, false, hand_room_opener(), {},
                 &stop, stop_at(7));
  ASSERT_TRUE(b.ok()) << b.error().message;
  EXPECT_TRUE(b->stopped);
  EXPECT_EQ(b->updates, 7);
  stop = false;
  b = train({"a", "b", "c"}, interrupted.string(), config, true, hand_room_opener(), {}, &stop,
            stop_at(14));
  ASSERT_TRUE(b.ok()) << b.error().message;
  EXPECT_TRUE(b->stopped);
  EXPECT_EQ(b->updates, 14);
  stop = false;
  b = train({"a", "b", "c"}, interrupted.string(), config, true, hand_room_opener(), {}, &stop, {});
  ASSERT_TRUE(b.ok()) << b.error().message;
  EXPECT_FALSE(b->stopped);
  EXPECT_EQ(b->updates, 16);

  // machine.txt: one line per session, from the update it started at.
  const std::string session = ": " + torch_build_info() + "; BLAS: " + blas_info() +
                              "; batched products: " + batched_products_info() + "\n";
  auto read_text_file = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_EQ(read_text_file(straight / "machine.txt"), "from update 0" + session);
  EXPECT_EQ(read_text_file(interrupted / "machine.txt"),
            "from update 0" + session + "from update 7" + session + "from update 14" + session);

  const auto x = read_log(straight / "log.csv"), y = read_log(interrupted / "log.csv");
  ASSERT_EQ(x.size(), 16u);
  ASSERT_EQ(y.size(), 16u);
  for (std::size_t i = 0; i < x.size(); ++i) {
    EXPECT_EQ(x[i].without_timing, y[i].without_timing) << "row " << i;
  }
  // Same weights: the same outputs on the same input.
  auto mx = DatModel::load((straight / "checkpoint.pt").string());
  auto my = DatModel::load((interrupted / "checkpoint.pt").string());
  ASSERT_TRUE(mx.ok() && my.ok());
  StepInput in;
  const auto& c = mx->config();
  in.image.assign(static_cast<std::size_t>(c.image_dim()), 0.3f);
  in.objects.assign(static_cast<std::size_t>(kCategories22 * c.object_dim()), 0.1f);
  in.tomg.assign(static_cast<std::size_t>(c.tomg_length * kEgoValues), 0.0f);
  in.target = *target_category_index("GarbageCan");
  mx->reset(1);
  my->reset(1);
  const auto ox = mx->step({in}), oy = my->step({in});
  EXPECT_EQ(ox[0].logits, oy[0].logits);
  EXPECT_EQ(ox[0].value, oy[0].value);

  // Another seed gives another run (the comparison above can fail).
  const auto other = testing::temp_folder() / "other";
  TrainConfig reseeded = config;
  reseeded.seed = 6;
  ASSERT_TRUE(
      train({"a", "b", "c"}, other.string(), reseeded, false, hand_room_opener(), {}, nullptr, {})
          .ok());
  const auto z = read_log(other / "log.csv");
  ASSERT_EQ(z.size(), 16u);
  EXPECT_NE(x[0].without_timing, z[0].without_timing);
}

// A kill during the last validation (after its checkpoint, before best.pt and
// best.txt) used to leave the resumed run without it: best.pt stayed the
// update-8 checkpoint where the uninterrupted run keeps update 16's.
TEST(DatTraining, AResumeRedoesAValidationThatAKillCutShort) {
  const auto straight = testing::temp_folder() / "val_straight";
  const auto killed = testing::temp_folder() / "val_killed";
  const TrainConfig config = small_config();  // 16 updates, validations at 8 and 16
  std::vector<std::int64_t> asked;
  const Validator validator = [&](const std::string&, std::int64_t update) -> Expected<float> {
    asked.push_back(update);
    return update == 16 ? 0.5f : 0.25f;
  };
  ASSERT_TRUE(
      train({"a"}, straight.string(), config, false, hand_room_opener(), validator, nullptr, {})
          .ok());
  EXPECT_EQ(slurp(straight / "best.txt"), "0.5 16\n");
  const Validator dies_at_16 = [&](const std::string& c, std::int64_t update) -> Expected<float> {
    if (update == 16) return make_error("validation", "killed");
    return validator(c, update);
  };
  auto cut =
      train({"a"}, killed.string(), config, false, hand_room_opener(), dies_at_16, nullptr, {});
  ASSERT_FALSE(cut.ok());
  EXPECT_EQ(slurp(killed / "best.txt"), "0.25 8\n");
  asked.clear();
  auto resumed =
      train({"a"}, killed.string(), config, true, hand_room_opener(), validator, nullptr, {});
  ASSERT_TRUE(resumed.ok()) << resumed.error().message;
  EXPECT_EQ(asked, std::vector<std::int64_t>{16});
  EXPECT_EQ(slurp(killed / "best.txt"), "0.5 16\n");
  // best.pt holds update 16's weights: the same outputs as the straight run's.
  auto mx = DatModel::load((straight / "best.pt").string());
  auto my = DatModel::load((killed / "best.pt").string());
  ASSERT_TRUE(mx.ok() && my.ok());
  StepInput in;
  in.image.assign(static_cast<std::size_t>(mx->config().image_dim()), 0.3f);
  in.objects.assign(static_cast<std::size_t>(kCategories22 * mx->config().object_dim()), 0.1f);
  in.tomg.assign(static_cast<std::size_t>(mx->config().tomg_length * kEgoValues), 0.0f);
  in.target = *target_category_index("GarbageCan");
  mx->reset(1);
  my->reset(1);
  EXPECT_EQ(mx->step({in})[0].logits, my->step({in})[0].logits);
  // A resume of the finished run validates update 16 again and keeps it.
  asked.clear();
  ASSERT_TRUE(
      train({"a"}, killed.string(), config, true, hand_room_opener(), validator, nullptr, {}).ok());
  EXPECT_EQ(asked, std::vector<std::int64_t>{16});
  EXPECT_EQ(slurp(killed / "best.txt"), "0.5 16\n");
}

TEST(DatTraining, BadRunsAreRefusedWithAReason) {
  const auto dir = testing::temp_folder();
  TrainConfig config = small_config();
  config.imitation_updates = 2;
  config.actor_critic_updates = 0;
  auto none =
      train({"a"}, (dir / "run").string(), config, true, hand_room_opener(), {}, nullptr, {});
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().message.find("no checkpoint"), std::string::npos);
  ASSERT_TRUE(
      train({"a"}, (dir / "run").string(), config, false, hand_room_opener(), {}, nullptr, {})
          .ok());
  auto again =
      train({"a"}, (dir / "run").string(), config, false, hand_room_opener(), {}, nullptr, {});
  ASSERT_FALSE(again.ok());
  EXPECT_NE(again.error().message.find("--resume"), std::string::npos);
  TrainConfig reseeded = config;
  reseeded.seed = 99;
  auto mismatch =
      train({"a"}, (dir / "run").string(), reseeded, true, hand_room_opener(), {}, nullptr, {});
  ASSERT_FALSE(mismatch.ok());
  EXPECT_NE(mismatch.error().message.find("seed=5"), std::string::npos) << mismatch.error().message;
  EXPECT_NE(mismatch.error().message.find("seed=99"), std::string::npos);
  TrainConfig bigger = config;
  bigger.variant = "ablation-1";
  EXPECT_FALSE(
      train({"a"}, (dir / "run").string(), bigger, true, hand_room_opener(), {}, nullptr, {}).ok());
  // A corrupt checkpoint is refused by name.
  std::ofstream(dir / "run" / "checkpoint.pt", std::ios::trunc) << "garbage";
  auto corrupt =
      train({"a"}, (dir / "run").string(), config, true, hand_room_opener(), {}, nullptr, {});
  ASSERT_FALSE(corrupt.ok());
  EXPECT_NE(corrupt.error().message.find("checkpoint.pt"), std::string::npos);
  // Flags that cannot work.
  TrainConfig blind = config;
  blind.environment.render = false;
  EXPECT_FALSE(
      train({"a"}, (dir / "blind").string(), blind, false, hand_room_opener(), {}, nullptr, {})
          .ok());
  EXPECT_FALSE(
      train({}, (dir / "empty").string(), config, false, hand_room_opener(), {}, nullptr, {}).ok());
  // A scene that cannot be opened is named.
  EnvironmentOpener broken =
      [](const std::string& scene) -> Expected<std::unique_ptr<EnvironmentInterface>> {
    return make_error(scene, "cannot open");
  };
  auto failed =
      train({"missing_scene"}, (dir / "broken").string(), config, false, broken, {}, nullptr, {});
  ASSERT_FALSE(failed.ok());
  EXPECT_NE(failed.error().message.find("missing_scene"), std::string::npos);
}

}  // namespace
}  // namespace datnav::dat
