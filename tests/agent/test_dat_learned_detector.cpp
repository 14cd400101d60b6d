// The learned detector (learned_detector.h): decoding of a hand-set network
// output, training on a tiny generated set (the loss falls, resuming gives the
// same detector), its rows on a real render against the oracle's, and the
// refusals (corrupt file, another target set, a resume of another configuration).
#include "datnav/dat/learned_detector.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "cnn_encoder_net.h"
#include "datnav/env/cached_environment.h"
#include "datnav/env/environment.h"
#include "datnav/env/state_cache.h"
#include "datnav/nav/world.h"
#include "datnav/scenes/primitive_room.h"
#include "detector_net.h"
#include "test_files.h"
#include "tiny_rooms.h"

namespace datnav::dat {
namespace {

namespace fs = std::filesystem;

// A 16 x 16-cell output whose only peak is category 3 at cell (5, 9) (column,
// row) with confidence sigmoid(2) and distances 0.1, 0.05, 0.2, 0.15.
TEST(LearnedDetector, DecodesTheHandSetPeakIntoItsBox) {
  const int grid = 16, categories = 22, embed = 4;
  DetectorNetImpl::Output out;
  out.heat = torch::full({1, categories, grid, grid}, -10.0f);
  out.heat[0][3][9][5] = 2.0f;
  out.box = torch::zeros({1, 4, grid, grid});
  const float d[4] = {0.1f, 0.05f, 0.2f, 0.15f};
  for (int k = 0; k < 4; ++k) out.box[0][k][9][5] = std::log(d[k]);  // log distances
  out.embed = torch::zeros({1, embed, grid, grid});
  for (int k = 0; k < embed; ++k) out.embed[0][k][9][5] = float(k + 1);
  Detections rows;
  std::vector<float> appearance;
  decode_rows(out, 0, 300, 200, 0.05f, rows, appearance);
  ASSERT_EQ(rows.size(), 22u);
  ASSERT_EQ(appearance.size(), std::size_t(22 * embed));
  for (int c = 0; c < categories; ++c) EXPECT_EQ(rows[c].present, c == 3) << c;
  const Detection& r = rows[3];
  EXPECT_NEAR(r.confidence, 1.0 / (1.0 + std::exp(-2.0)), 1e-6);
  // Cell centre (5.5 / 16, 9.5 / 16) = (0.34375, 0.59375) of the image.
  EXPECT_NEAR(r.box[0], (0.34375 - 0.1) * 300, 1e-3);
  EXPECT_NEAR(r.box[1], (0.59375 - 0.05) * 200, 1e-3);
  EXPECT_NEAR(r.box[2], (0.34375 + 0.2) * 300, 1e-3);
  EXPECT_NEAR(r.box[3], (0.59375 + 0.15) * 200, 1e-3);
  for (int k = 0; k < embed; ++k) EXPECT_FLOAT_EQ(appearance[3 * embed + k], float(k + 1));
  for (int k = 0; k < embed; ++k) EXPECT_FLOAT_EQ(appearance[0 * embed + k], 0.0f);
  // Below min_confidence: absent.
  decode_rows(out, 0, 300, 200, 0.9f, rows, appearance);
  EXPECT_FALSE(rows[3].present);
}

using testing::tiny_set;
using testing::TinySet;

DetectorTrainingConfig tiny_config() {
  DetectorTrainingConfig c;
  c.size = 48;
  c.width = 8;
  c.embed = 4;
  c.render_size = 64;
  c.samples = 96;
  c.val_samples = 16;
  c.epochs = 12;
  c.batch = 8;
  c.learning_rate = 5e-3f;
  c.seed = 3;
  return c;
}

// Rows and appearance of `file` on the frame of `scene` at its first state.
std::pair<Detections, std::vector<float>> rows_on(const std::string& file,
                                                  const std::string& scene) {
  auto detector = make_learned_detector(file, ai2thor_target_set());
  EXPECT_TRUE(detector) << (detector ? "" : detector.error().message);
  EnvironmentConfig config;
  config.render_config.set_image_size(64);
  auto env = open_live_environment(scene, WorldOptions{}, config);
  EXPECT_TRUE(env);
  (*env)->reset((*env)->state_pose(0), 0, 0);
  // The frame the environment rendered, through the detector directly.
  const Observation& o = (*env)->reset((*env)->state_pose(0), 0, 0);
  Detections rows;
  std::vector<float> appearance;
  (*detector)->detect(o.rgb->data(), o.width, o.height, rows, appearance);
  return {rows, appearance};
}

TEST(LearnedDetector, TrainingLowersTheLossAndResumingGivesTheSameDetector) {
  const auto dir = testing::temp_folder();
  const TinySet set = tiny_set(dir);
  const DetectorTrainingConfig c = tiny_config();
  auto straight = train_detector(set.train, set.val, c, (dir / "straight").string());
  ASSERT_TRUE(straight) << straight.error().message;
  ASSERT_EQ(straight->epochs.size(), 12u);
  EXPECT_LT(straight->epochs.back().train_loss, 0.75 * straight->initial_loss)
      << straight->initial_loss;
  EXPECT_LT(straight->epochs.back().val_loss, straight->epochs.front().val_loss);
  EXPECT_TRUE(fs::exists(dir / "straight" / "detector.pt"));
  EXPECT_TRUE(fs::exists(dir / "straight" / "log.csv"));
  EXPECT_FALSE(fs::exists(dir / "straight" / "resume.pt"));  // removed when finished

  // 5 epochs (stop_after), then --resume to 12: the same weights as 12 at once.
  DetectorTrainingConfig first = c;
  first.stop_after = 5;
  auto part = train_detector(set.train, set.val, first, (dir / "resumed").string());
  ASSERT_TRUE(part) << part.error().message;
  EXPECT_FALSE(part->finished);
  EXPECT_EQ(part->epochs.size(), 5u);
  EXPECT_FALSE(fs::exists(dir / "resumed" / "detector.pt"));
  EXPECT_TRUE(fs::exists(dir / "resumed" / "resume.pt"));
  // Without --resume a cut-short run is not overwritten.
  auto refused = train_detector(set.train, set.val, c, (dir / "resumed").string());
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("--resume"), std::string::npos);
  DetectorTrainingConfig other = c;
  other.resume = true;
  other.epochs = 14;  // another configuration (its learning-rate schedule differs): refused
  auto mismatch = train_detector(set.train, set.val, other, (dir / "resumed").string());
  ASSERT_FALSE(mismatch);
  EXPECT_NE(mismatch.error().message.find("another configuration"), std::string::npos);
  DetectorTrainingConfig again = c;
  again.resume = true;
  auto rest = train_detector(set.train, set.val, again, (dir / "resumed").string());
  ASSERT_TRUE(rest) << rest.error().message;
  const auto a = rows_on((dir / "straight" / "detector.pt").string(), set.val[0]);
  const auto b = rows_on((dir / "resumed" / "detector.pt").string(), set.val[0]);
  ASSERT_EQ(a.first.size(), b.first.size());
  for (std::size_t r = 0; r < a.first.size(); ++r) {
    EXPECT_EQ(a.first[r].present, b.first[r].present);
    EXPECT_FLOAT_EQ(a.first[r].confidence, b.first[r].confidence);
  }
  EXPECT_EQ(a.second, b.second);
  fs::remove_all(dir);
}

TEST(LearnedDetector, RowsOnARealRenderDifferFromTheOraclesAndCarryAppearance) {
  const auto dir = testing::temp_folder();
  const TinySet set = tiny_set(dir);
  const std::string file = (dir / "untrained.pt").string();
  ASSERT_TRUE(write_untrained_detector(file, tiny_config()));
  register_pixel_detector_factory(make_learned_detector);
  EnvironmentConfig learned, oracle;
  learned.render_config.set_image_size(64);
  oracle.render_config = learned.render_config;
  apply_detector_spec(*parse_detector_spec("learned:" + file), learned);
  auto le = open_live_environment(set.val[0], WorldOptions{}, learned);
  auto oe = open_live_environment(set.val[0], WorldOptions{}, oracle);
  ASSERT_TRUE(le && oe);
  int differ = 0, oracle_present = 0;
  for (int s = 0; s < (*le)->state_count(); s += 7) {
    const Observation& a = (*le)->reset((*le)->state_pose(s), 0, 0);
    const Observation& b = (*oe)->reset((*oe)->state_pose(s), 0, 0);
    ASSERT_EQ(a.detections.size(), b.detections.size());
    EXPECT_EQ(a.appearance_dim, 4);
    EXPECT_EQ(a.appearance.size(), a.detections.size() * 4);
    EXPECT_EQ(b.appearance_dim, 0);
    for (std::size_t r = 0; r < a.detections.size(); ++r) {
      oracle_present += b.detections[r].present;
      differ += a.detections[r].present != b.detections[r].present ||
                a.detections[r].confidence != b.detections[r].confidence;
    }
  }
  EXPECT_GT(oracle_present, 0);
  EXPECT_GT(differ, 0);
  fs::remove_all(dir);
}

// The shipped detector through the oneDNN graph (conv_stack.h, the default)
// against LibTorch's forward on 300-px renders of a room: the network's
// outputs to 1e-4 of their range, and the rows they decode to. A row may only
// differ where LibTorch's own outputs are that close to a decision: its best
// cell within 1e-4 of the next, or its confidence within 1e-4 of the threshold.
TEST(LearnedDetector, TheOneDnnGraphGivesLibTorchsOutputsAndRowsOnRenders) {
  if (!conv_stack_available()) GTEST_SKIP() << "built without oneDNN (libdnnl-dev)";
  const std::string file = DATNAV_SOURCE_DIR "/models/detector-cpu.pt";
  auto loaded = load_detector(file);
  ASSERT_TRUE(loaded) << loaded.error().message;
  DetectorNetImpl& net = *loaded->net;
  net.eval();
  std::string why;
  auto stack = detector_stack(net, ConvAlgorithm::kWinograd, &why);
  ASSERT_TRUE(stack) << why;
  auto torch_rows = make_learned_detector_on(file, ai2thor_target_set(), ConvBackend::kTorch);
  auto dnnl_rows = make_learned_detector_on(file, ai2thor_target_set(), ConvBackend::kWinograd);
  ASSERT_TRUE(torch_rows && dnnl_rows);
  const auto dir = testing::temp_folder();
  const TinySet set = tiny_set(dir);
  EnvironmentConfig config;
  config.render_config.set_image_size(300);
  auto env = open_live_environment(set.train[0], WorldOptions{}, config);
  ASSERT_TRUE(env) << env.error().message;
  double worst[3] = {0, 0, 0};
  int rows = 0, present = 0, near_decision = 0;
  for (int s = 0; s < (*env)->state_count(); s += (*env)->state_count() / 12 + 1) {
    const Observation& o = (*env)->reset((*env)->state_pose(s), 0, 0);
    torch::NoGradGuard no_grad;
    const auto image = preprocess_rgb(o.rgb->data(), o.width, o.height, net.shape.size);
    const auto want = net.forward(image.unsqueeze(0));
    stack->run(image.data_ptr<float>());
    const torch::Tensor wanted[3] = {want.heat[0], want.box[0], want.embed[0]};
    for (int k = 0; k < 3; ++k) {
      const auto got = torch::from_blob(const_cast<float*>(stack->output(k)), wanted[k].sizes());
      const double range = wanted[k].abs().max().item<double>();
      ASSERT_GT(range, 0.0);
      worst[k] = std::max(worst[k], (got - wanted[k]).abs().max().item<double>() / range);
    }
    Detections a, b;
    std::vector<float> va, vb;
    (*torch_rows)->detect(o.rgb->data(), o.width, o.height, a, va);
    (*dnnl_rows)->detect(o.rgb->data(), o.width, o.height, b, vb);
    ASSERT_EQ(a.size(), b.size());
    const auto heat = torch::sigmoid(want.heat[0]).flatten(1);  // [C, cells]
    const int dims = net.shape.embed;
    for (std::size_t c = 0; c < a.size(); ++c) {
      ++rows;
      const auto top = heat[static_cast<std::int64_t>(c)].topk(2);
      const float best = std::get<0>(top)[0].item<float>(),
                  next = std::get<0>(top)[1].item<float>();
      if (best - next < 1e-4f || std::abs(best - loaded->min_confidence) < 1e-4f) {
        ++near_decision;
        continue;
      }
      EXPECT_EQ(a[c].present, b[c].present) << s << " " << c;
      present += a[c].present;
      if (!a[c].present) continue;
      EXPECT_NEAR(a[c].confidence, b[c].confidence, 1e-5) << s << " " << c;
      for (int j = 0; j < 4; ++j) EXPECT_NEAR(a[c].box[j], b[c].box[j], 0.05) << s << " " << c;
      for (int k = 0; k < dims; ++k)
        EXPECT_NEAR(va[c * dims + k], vb[c * dims + k], 1e-4 * (1 + std::abs(va[c * dims + k])));
    }
  }
  for (int k = 0; k < 3; ++k) EXPECT_LT(worst[k], 1e-4) << "output " << k;
  EXPECT_GT(present, 10);
  EXPECT_LT(near_decision, rows / 20) << "too few rows compared";
  fs::remove_all(dir);
}

// A state cache built with the learned detector serves exactly the live rows
// and appearance; a cache without them, or a run naming another file, is refused.
TEST(LearnedDetector, ACacheServesTheLiveRows) {
  const auto dir = testing::temp_folder();
  const TinySet set = tiny_set(dir);
  const std::string file = (dir / "d.pt").string();
  ASSERT_TRUE(write_untrained_detector(file, tiny_config()));
  register_pixel_detector_factory(make_learned_detector);
  auto world = open_world(set.val[0]);
  ASSERT_TRUE(world) << world.error().message;
  StateCacheConfig cache_config;
  cache_config.render_size = 64;
  cache_config.image_size = 0;
  cache_config.learned_detector = file;
  const std::string cache_dir = (dir / "cache" / "room_b").string();
  auto written = write_state_cache(**world, cache_dir, {"room_b", "", "", 0}, cache_config);
  ASSERT_TRUE(written) << written.error().message;
  cache_config.learned_detector.clear();
  const std::string plain_dir = (dir / "cache" / "plain").string();
  ASSERT_TRUE(write_state_cache(**world, plain_dir, {"plain", "", "", 0}, cache_config));

  EnvironmentConfig config;
  config.render_config.set_image_size(64);
  apply_detector_spec(*parse_detector_spec("learned:" + file), config);
  auto live = open_live_environment(set.val[0], WorldOptions{}, config);
  auto cached = open_cached_environment(cache_dir, config);
  ASSERT_TRUE(live) << live.error().message;
  ASSERT_TRUE(cached) << cached.error().message;
  int present = 0;
  for (int s = 0; s < (*live)->state_count(); s += 5) {
    const Observation& a = (*live)->reset((*live)->state_pose(s), 1, 0);
    const Observation& b = (*cached)->reset((*cached)->state_pose(s), 1, 0);
    ASSERT_EQ(a.detections.size(), b.detections.size());
    for (std::size_t r = 0; r < a.detections.size(); ++r) {
      EXPECT_EQ(a.detections[r].present, b.detections[r].present) << s;
      EXPECT_EQ(a.detections[r].confidence, b.detections[r].confidence) << s;
      EXPECT_EQ(a.detections[r].box, b.detections[r].box) << s;
      present += a.detections[r].present;
    }
    EXPECT_EQ(a.appearance, b.appearance) << s;
    EXPECT_EQ(b.appearance_dim, 4);
    EXPECT_EQ((*live)->truth().detector_sees, (*cached)->truth().detector_sees);
  }
  EXPECT_GT(present, 0);
  // Environments on one shared cache (as training's slots are) serve the same
  // rows from one table of learned rows, read once.
  auto read = read_state_cache(cache_dir);
  ASSERT_TRUE(read) << read.error().message;
  ASSERT_TRUE(load_cache_tables(*read, config));
  ASSERT_NE(read->learned, nullptr);
  auto shared = std::make_shared<const StateCache>(std::move(read).value());
  auto first = make_cached_environment(shared, config);
  auto second = make_cached_environment(shared, config);
  ASSERT_TRUE(first && second);
  for (int s = 0; s < (*cached)->state_count(); s += 7) {
    const Observation& a = (*cached)->reset((*cached)->state_pose(s), 1, 0);
    for (auto* env : {&*first, &*second}) {
      const Observation& b = (*env)->reset((*env)->state_pose(s), 1, 0);
      for (std::size_t r = 0; r < a.detections.size(); ++r) {
        EXPECT_EQ(a.detections[r].present, b.detections[r].present) << s;
        EXPECT_EQ(a.detections[r].confidence, b.detections[r].confidence) << s;
        EXPECT_EQ(a.detections[r].box, b.detections[r].box) << s;
      }
      EXPECT_EQ(a.appearance, b.appearance) << s;
    }
  }
  EXPECT_EQ(shared.use_count(), 3);
  auto none = open_cached_environment(plain_dir, config);
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("holds no rows of learned:"), std::string::npos)
      << none.error().message;
  const std::string other = (dir / "other.pt").string();
  DetectorTrainingConfig c = tiny_config();
  c.seed = 99;
  ASSERT_TRUE(write_untrained_detector(other, c));
  apply_detector_spec(*parse_detector_spec("learned:" + other), config);
  auto mismatch = open_cached_environment(cache_dir, config);
  ASSERT_FALSE(mismatch);
  EXPECT_NE(mismatch.error().message.find("the run asks for learned:" + other), std::string::npos)
      << mismatch.error().message;
  fs::remove_all(dir);
}

TEST(LearnedDetector, BadFilesAndAnotherTargetSetAreRefused) {
  const auto dir = testing::temp_folder();
  const std::string corrupt = (dir / "corrupt.pt").string();
  std::ofstream(corrupt) << "not a checkpoint";
  auto bad = make_learned_detector(corrupt, ai2thor_target_set());
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find(corrupt + ": not a datnav detector file"), std::string::npos)
      << bad.error().message;
  auto missing = make_learned_detector((dir / "missing.pt").string(), ai2thor_target_set());
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("no such detector file"), std::string::npos);
  const std::string file = (dir / "d.pt").string();
  ASSERT_TRUE(write_untrained_detector(file, tiny_config()));
  auto other = make_learned_detector(file, robothor_target_set());
  ASSERT_FALSE(other);
  EXPECT_NE(other.error().message.find("detects the ai2thor target set; the scene uses robothor"),
            std::string::npos)
      << other.error().message;
  // A folder holding detector.pt stands for it.
  fs::create_directories(dir / "run");
  fs::copy_file(file, dir / "run" / "detector.pt");
  EXPECT_TRUE(make_learned_detector((dir / "run").string(), ai2thor_target_set()));
  auto info = read_learned_detector_info(file);
  ASSERT_TRUE(info);
  EXPECT_EQ(info->embed, 4);
  EXPECT_EQ(info->size, 48);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace datnav::dat
