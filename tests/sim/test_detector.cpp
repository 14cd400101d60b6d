#include "datnav/sim/detector.h"

#include <gtest/gtest.h>

#include <cmath>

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
    rc.width = rc.height = 100;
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

}  // namespace
}  // namespace datnav
