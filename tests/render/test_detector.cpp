#include "datnav/render/detector.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "datnav/env/environment.h"

#include "render_test_scene.h"

namespace datnav {
namespace {

int row(const char* category) { return *target_category_index(category); }

// Objects: 0 Bowl, 1 Bowl, 2 Sink, 3 Shelf (not a target).
Scene four_objects() {
  Scene scene;
  for (const char* c : {"Bowl", "Bowl", "Sink", "Shelf"}) {
    SceneObject o;
    o.id = std::string(c) + "_" + std::to_string(scene.objects.size());
    o.category = c;
    scene.objects.push_back(o);
  }
  return scene;
}

// 10 x 10 frame: Bowl 0 on 4 pixels, Bowl 1 on a 3 x 3 block at (5..7, 2..4),
// Sink 2 on one pixel, Shelf 3 on 20 pixels.
Frame hand_frame() {
  Frame f;
  f.width = f.height = 10;
  f.vertical_fov_deg = 90;
  f.instance.assign(100, kInstanceBackground);
  for (int u = 0; u < 4; ++u) f.instance[u] = 0;
  for (int v = 2; v <= 4; ++v)
    for (int u = 5; u <= 7; ++u) f.instance[v * 10 + u] = 1;
  f.instance[99] = 2;
  for (int i = 60; i < 80; ++i) f.instance[i] = 3;
  return f;
}

TEST(Detector, OracleTakesTheLargestInstancePerCategory) {
  const Scene scene = four_objects();
  const Detector detector(scene);
  const Detections d = detector.detect(hand_frame(), 0);
  const Detection& bowl = d[row("Bowl")];
  ASSERT_TRUE(bowl.present);
  EXPECT_EQ(bowl.object, 1);
  EXPECT_EQ(bowl.pixels, 9);
  EXPECT_EQ(bowl.box, (std::array<float, 4>{5, 2, 8, 5}));
  // c = 1 - exp(-(9 / 100) / 0.002)
  EXPECT_NEAR(bowl.confidence, 1.0f - std::exp(-0.09f / 0.002f), 1e-6f);
  const Detection& sink = d[row("Sink")];
  ASSERT_TRUE(sink.present);
  EXPECT_NEAR(sink.confidence, 1.0f - std::exp(-0.01f / 0.002f), 1e-6f);
  EXPECT_EQ(sink.box, (std::array<float, 4>{9, 9, 10, 10}));
  int present = 0;
  for (const auto& det : d) present += det.present;
  EXPECT_EQ(present, 2);  // the shelf is not a target category
}

TEST(Detector, RowsFollowTheScenesTargetSet) {
  // The same objects and frame in an apartment: RoboTHOR's 13 rows. Bowl is
  // row 4 there (AlarmClock, Apple, BaseballBat, BasketBall, Bowl, ...); Sink is
  // no RoboTHOR target, so only the bowl is detected.
  Scene scene = four_objects();
  scene.room_type = "apartment";
  const Detector detector(scene);
  EXPECT_EQ(detector.rows(), 13);
  const Detections d = detector.detect(hand_frame(), 0);
  ASSERT_EQ(d.size(), 13u);
  ASSERT_TRUE(d[4].present);
  EXPECT_EQ(d[4].object, 1);
  EXPECT_EQ(d[4].pixels, 9);
  EXPECT_EQ(d[4].box, (std::array<float, 4>{5, 2, 8, 5}));
  int present = 0;
  for (const auto& det : d) present += det.present;
  EXPECT_EQ(present, 1);
  // scene.json's target_set overrides the room type: the 22 rows again.
  scene.target_set = "ai2thor";
  const Detections thor = Detector(scene).detect(hand_frame(), 0);
  ASSERT_EQ(thor.size(), 22u);
  EXPECT_TRUE(thor[row("Sink")].present);
  // A single room (and a bare mesh) keeps the paper's 22.
  EXPECT_EQ(Detector(four_objects()).rows(), 22);
}

TEST(Detector, ConfidenceGrowsWithVisibleArea) {
  DetectorConfig config;
  config.area_scale = 0.05f;
  float last = 0;
  for (float z : {3.0f, 2.0f, 1.2f}) {
    const Scene scene = testing::make_box_scene({0, 1.5f, z}, {0.3f, 0.3f, 0.3f});
    RenderConfig rc;
    rc.set_image_size(100);
    DATNAV_RENDERER(r, scene, rc);
    const Detections d = Detector(scene, config).detect(r.render(AgentPose{}, ProtocolConfig{}), 0);
    const Detection& bowl = d[row("Bowl")];
    ASSERT_TRUE(bowl.present);
    EXPECT_GT(bowl.confidence, last) << z;
    last = bowl.confidence;
  }
}

TEST(Detector, MinPixels) {
  DetectorConfig config;
  config.min_pixels = 2;
  const Detections d = Detector(four_objects(), config).detect(hand_frame(), 0);
  EXPECT_FALSE(d[row("Sink")].present);
  EXPECT_TRUE(d[row("Bowl")].present);
}

DetectorConfig noisy(std::uint64_t seed) {
  DetectorConfig c;
  c.box_jitter = 0.1f;
  c.confidence_noise = 0.1f;
  c.miss_rate = 0.2f;
  c.false_positive_rate = 0.05f;
  c.seed = seed;
  return c;
}

bool same(const Detections& a, const Detections& b) {
  for (int c = 0; c < kNumTargetCategories; ++c) {
    if (a[c].present != b[c].present || a[c].confidence != b[c].confidence || a[c].box != b[c].box)
      return false;
  }
  return true;
}

TEST(Detector, NoiseIsSeededAndKeyedByFrame) {
  const Scene scene = four_objects();
  const Frame f = hand_frame();
  const Detector a(scene, noisy(7)), b(scene, noisy(7)), c(scene, noisy(8));
  int differ_by_key = 0, differ_by_seed = 0;
  for (std::uint64_t key = 0; key < 50; ++key) {
    EXPECT_TRUE(same(a.detect(f, key), b.detect(f, key)));
    differ_by_key += !same(a.detect(f, key), a.detect(f, key + 1));
    differ_by_seed += !same(a.detect(f, key), c.detect(f, key));
  }
  EXPECT_GT(differ_by_key, 40);
  EXPECT_GT(differ_by_seed, 40);
}

TEST(Detector, MissAndFalsePositiveRates) {
  const Scene scene = four_objects();
  const Frame f = hand_frame();
  DetectorConfig config;
  config.miss_rate = 0.3f;
  config.false_positive_rate = 0.1f;
  const Detector detector(scene, config);
  int kept = 0, false_positives = 0;
  const int frames = 4000;
  for (int key = 0; key < frames; ++key) {
    const Detections d = detector.detect(f, key);
    kept += d[row("Bowl")].present;
    for (const auto& det : d) {
      if (!det.present || det.object >= 0) continue;
      ++false_positives;
      EXPECT_LT(det.confidence, config.false_positive_max_confidence);
      EXPECT_GE(det.box[0], 0.0f);
      EXPECT_LE(det.box[2], 10.0f);
      EXPECT_LT(det.box[0], det.box[2]);
    }
  }
  EXPECT_NEAR(double(kept) / frames, 0.7, 0.03);
  // 20 categories are absent from the frame.
  EXPECT_NEAR(double(false_positives) / (frames * 20.0), 0.1, 0.01);
}

TEST(Detector, JitteredBoxesStayNearTheTruth) {
  DetectorConfig config;
  config.box_jitter = 0.05f;
  const Detector detector(four_objects(), config);
  double mean_x0 = 0;
  for (int key = 0; key < 2000; ++key) {
    const Detection bowl = detector.detect(hand_frame(), key)[row("Bowl")];
    ASSERT_TRUE(bowl.present);
    ASSERT_LE(bowl.box[0], bowl.box[2]);
    mean_x0 += bowl.box[0] / 2000.0;
  }
  EXPECT_NEAR(mean_x0, 5.0, 0.02);  // 3 px box, std. dev. 0.15 px
}

TEST(DetectorSpec, ParsesEveryForm) {
  auto oracle = parse_detector_spec("oracle");
  ASSERT_TRUE(oracle) << oracle.error().message;
  EXPECT_EQ(oracle->kind, DetectorSpec::Kind::Oracle);
  EXPECT_EQ(oracle->text(), "oracle");

  auto plain = parse_detector_spec("noisy");
  ASSERT_TRUE(plain) << plain.error().message;
  EXPECT_EQ(plain->kind, DetectorSpec::Kind::Noisy);
  EXPECT_FLOAT_EQ(plain->noise.miss_rate, kNoisyMiss);
  EXPECT_FLOAT_EQ(plain->noise.box_jitter, kNoisyJitter);
  EXPECT_FLOAT_EQ(plain->noise.confidence_noise, kNoisyConfidence);
  EXPECT_FLOAT_EQ(plain->noise.false_positive_rate, kNoisyFalsePositive);
  EXPECT_EQ(plain->text(), "noisy:miss=0.2,jitter=0.1,conf=0.1,fp=0.02");

  // Given keys replace the defaults; the others keep them.
  auto some = parse_detector_spec("noisy:miss=0.5,fp=0");
  ASSERT_TRUE(some) << some.error().message;
  EXPECT_FLOAT_EQ(some->noise.miss_rate, 0.5f);
  EXPECT_FLOAT_EQ(some->noise.false_positive_rate, 0.0f);
  EXPECT_FLOAT_EQ(some->noise.box_jitter, kNoisyJitter);
  EXPECT_EQ(some->text(), "noisy:miss=0.5,jitter=0.1,conf=0.1,fp=0");
  // The text parses back to the same spec.
  auto again = parse_detector_spec(some->text());
  ASSERT_TRUE(again);
  EXPECT_EQ(again->text(), some->text());

  auto learned = parse_detector_spec("learned:runs/det/detector.pt");
  ASSERT_TRUE(learned) << learned.error().message;
  EXPECT_EQ(learned->kind, DetectorSpec::Kind::Learned);
  EXPECT_EQ(learned->file, "runs/det/detector.pt");
  EXPECT_EQ(learned->text(), "learned:runs/det/detector.pt");
}

// "learned" is the shipped models/detector-cpu.pt; any file with its bytes is
// recorded as "learned", so checkpoints and run ids hold no machine's paths.
TEST(DetectorSpec, LearnedNamesTheShippedDetectorWhereverItsBytesLie) {
  auto shipped = parse_detector_spec("learned");
  ASSERT_TRUE(shipped) << shipped.error().message;
  EXPECT_EQ(shipped->kind, DetectorSpec::Kind::Learned);
  EXPECT_EQ(std::filesystem::path(shipped->file).filename(), "detector-cpu.pt");
  EXPECT_TRUE(std::filesystem::is_regular_file(shipped->file));
  EXPECT_EQ(shipped->text(), "learned");
  const auto dir = std::filesystem::temp_directory_path() /
                   ("datnav_shipped_detector_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto copy = dir / "copy.pt", changed = dir / "detector-cpu.pt";
  std::filesystem::copy_file(shipped->file, copy);
  std::filesystem::copy_file(shipped->file, changed);
  std::fstream(changed, std::ios::in | std::ios::out | std::ios::binary).put('X');
  EXPECT_EQ(shipped_detector_name(copy.string()), kShippedDetector);
  EXPECT_EQ(shipped_detector_name(changed.string()), "");
  EXPECT_EQ(shipped_detector_name((dir / "missing.pt").string()), "");
  // The apartments' shipped detector by its builtin name.
  auto robothor = parse_detector_spec("learned:builtin:detector-robothor-cpu");
  ASSERT_TRUE(robothor) << robothor.error().message;
  EXPECT_EQ(robothor->text(), "learned:builtin:detector-robothor-cpu");
  EXPECT_EQ(shipped_detector_name(robothor->file), kShippedRobothorDetector);
  auto unknown = parse_detector_spec("learned:builtin:no-such-detector");
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("no-such-detector.pt' not found"), std::string::npos)
      << unknown.error().message;
  EXPECT_EQ(parse_detector_spec("learned:" + copy.string())->text(), "learned");
  EXPECT_EQ(parse_detector_spec("learned:" + changed.string())->text(),
            "learned:" + changed.string());
  // A path recorded on another machine, named like a shipped detector, is it.
  auto elsewhere = parse_detector_spec("learned:/nonexistent/machine/models/detector-cpu.pt");
  ASSERT_TRUE(elsewhere);
  EXPECT_EQ(elsewhere->file, shipped->file);
  EXPECT_EQ(elsewhere->text(), "learned");
  EXPECT_EQ(parse_detector_spec("learned:/nonexistent/other.pt")->file, "/nonexistent/other.pt");
  // A checkpoint that records "learned" runs with the copy, not with a file
  // that only shares the name.
  EXPECT_TRUE(
      check_same_detector("m.pt", "learned", *parse_detector_spec("learned:" + copy.string())));
  EXPECT_FALSE(
      check_same_detector("m.pt", "learned", *parse_detector_spec("learned:" + changed.string())));
  // The answer is kept per pair of files but follows a file rewritten in place.
  const auto changed_spec = *parse_detector_spec("learned:" + changed.string());
  const std::string recorded = "learned:" + copy.string();
  EXPECT_FALSE(check_same_detector("m.pt", recorded, changed_spec));
  EXPECT_FALSE(check_same_detector("m.pt", recorded, changed_spec));  // asked again
  std::filesystem::copy_file(copy, changed, std::filesystem::copy_options::overwrite_existing);
  // (Same size: the modification time tells; set it apart explicitly, as the
  // file system's clock may not have ticked since the first write.)
  std::filesystem::last_write_time(
      changed, std::filesystem::last_write_time(changed) + std::chrono::seconds(2));
  EXPECT_TRUE(check_same_detector("m.pt", recorded, changed_spec));
  std::ofstream(changed, std::ios::app) << "x";
  EXPECT_FALSE(check_same_detector("m.pt", recorded, changed_spec));
  std::filesystem::remove_all(dir);
}

TEST(DetectorSpec, BadSpecsGiveOneLineNamingTheProblem) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"", "expected oracle"},
      {"perfect", "expected oracle"},
      {"learned:", "needs a FILE"},
      {"noisy:", "needs key=value"},
      {"noisy:miss", "not key=value"},
      {"noisy:miss=", "not key=value"},
      {"noisy:miss=1.5", "not a number in 0..1"},
      {"noisy:miss=-0.1", "not a number in 0..1"},
      {"noisy:miss=abc", "not a number in 0..1"},
      {"noisy:miss=0.1,", "not key=value"},
      {"noisy:blur=0.1", "unknown key \"blur\""},
      {"noisy:miss=nan", "not a number in 0..1"}};
  for (const auto& [text, what] : bad) {
    auto spec = parse_detector_spec(text);
    ASSERT_FALSE(spec) << text;
    const std::string& m = spec.error().message;
    EXPECT_NE(m.find("--detector \"" + text + "\""), std::string::npos) << m;
    EXPECT_NE(m.find(what), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
}

TEST(DetectorSpec, ApplyAndDescribeAnEnvironmentConfig) {
  EnvironmentConfig config;
  config.detector.seed = 7;
  apply_detector_spec(*parse_detector_spec("noisy:miss=0.3"), config);
  EXPECT_FLOAT_EQ(config.detector.miss_rate, 0.3f);
  EXPECT_EQ(config.detector.seed, 7u);  // kept
  EXPECT_EQ(detector_spec_of(config).text(), "noisy:miss=0.3,jitter=0.1,conf=0.1,fp=0.02");
  apply_detector_spec(*parse_detector_spec("learned:d.pt"), config);
  EXPECT_FLOAT_EQ(config.detector.miss_rate, 0.0f);
  EXPECT_EQ(config.learned_detector, "d.pt");
  EXPECT_EQ(detector_spec_of(config).text(), "learned:d.pt");
  apply_detector_spec(*parse_detector_spec("oracle"), config);
  EXPECT_TRUE(config.learned_detector.empty());
  EXPECT_EQ(detector_spec_of(config).text(), "oracle");
}

TEST(DetectorSpec, ACheckpointsDetectorMustBeTheRunsDetector) {
  EXPECT_TRUE(check_same_detector("m.pt", "oracle", *parse_detector_spec("oracle")));
  auto other = check_same_detector("m.pt", "oracle", *parse_detector_spec("noisy"));
  ASSERT_FALSE(other);
  EXPECT_NE(other.error().message.find("m.pt: was trained with --detector oracle but the run "
                                       "uses noisy:miss=0.2"),
            std::string::npos)
      << other.error().message;
  EXPECT_FALSE(check_same_detector("m.pt", "noisy:miss=0.1", *parse_detector_spec("noisy")));
  EXPECT_TRUE(check_same_detector("m.pt", "noisy:miss=0.2", *parse_detector_spec("noisy")));
  // Learned files: the same bytes under another path are the same detector.
  const auto dir = std::filesystem::temp_directory_path() /
                   ("datnav_same_detector_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (const auto& [name, bytes] : {std::pair{"a.pt", "AAAA"}, {"b.pt", "AAAA"}, {"c.pt", "CCCC"}})
    std::ofstream(dir / name) << bytes;
  const std::string a = (dir / "a.pt").string(), b = (dir / "b.pt").string(),
                    c = (dir / "c.pt").string();
  EXPECT_TRUE(check_same_detector("m.pt", "learned:" + a, *parse_detector_spec("learned:" + b)));
  EXPECT_FALSE(check_same_detector("m.pt", "learned:" + a, *parse_detector_spec("learned:" + c)));
  EXPECT_FALSE(check_same_detector("m.pt", "learned:" + a, *parse_detector_spec("oracle")));
  std::filesystem::remove_all(dir);
}

TEST(DetectorSpec, WithoutARegisteredFactoryLearnedDetectorsAreRefused) {
  register_pixel_detector_factory({});
  auto made = make_pixel_detector("d.pt", ai2thor_target_set());
  ASSERT_FALSE(made);
  EXPECT_NE(made.error().message.find("learned:d.pt: this program has no learned detectors"),
            std::string::npos)
      << made.error().message;
}

}  // namespace
}  // namespace datnav
