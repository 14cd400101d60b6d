#include "datnav/dat/tomg.h"

#include <gtest/gtest.h>

#include <cmath>

namespace datnav::dat {
namespace {

TomgNode node(float confidence, float x, float z, float rotation = 0, float horizon = 0) {
  TomgNode n;
  n.box = {0.1f, 0.2f, 0.3f, 0.4f};
  n.confidence = confidence;
  n.x = x;
  n.z = z;
  n.rotation = rotation;
  n.horizon = horizon;
  return n;
}

// A hand-made trajectory: two frames below or at cf, then four target-visible nodes.
void walk(Tomg& tomg) {
  EXPECT_FALSE(tomg.observe(node(0.2f, 0, 0)));
  EXPECT_FALSE(tomg.observe(node(0.4f, 0, 0)));        // cf = 0.4 must be exceeded
  EXPECT_TRUE(tomg.observe(node(0.5f, 0, 0.25f)));     // A
  EXPECT_TRUE(tomg.observe(node(0.9f, 0.25f, 0.5f)));  // B
  EXPECT_TRUE(tomg.observe(node(0.7f, 1, 1)));         // C
  EXPECT_TRUE(tomg.observe(node(0.8f, 0, 1.5f)));      // D
}

TEST(Tomg, NodeHasNineValues) {
  const auto v = node(0.9f, 1, 2, 45, 30).values();
  const std::array<float, 9> want = {0.1f, 0.2f, 0.3f, 0.4f, 0.9f, 1, 2, 45, 30};
  EXPECT_EQ(v, want);
}

TEST(Tomg, FiltersByConfidenceAndKeepsTheLatestInPath) {
  Tomg tomg(3, 0.4f, TomgKeep::LatestInPath);
  walk(tomg);
  const auto kept = tomg.kept({0, 0, 0, 0});
  ASSERT_EQ(kept.size(), 3u);
  EXPECT_FLOAT_EQ(kept[0].confidence, 0.9f);  // B, C, D: A dropped
  EXPECT_FLOAT_EQ(kept[1].confidence, 0.7f);
  EXPECT_FLOAT_EQ(kept[2].confidence, 0.8f);
}

TEST(Tomg, KeepsTheNearestInSpaceInVisitOrder) {
  Tomg tomg(3, 0.4f, TomgKeep::NearestInSpace);
  walk(tomg);
  // From (0, 0): A 0.0625, B 0.3125, C 2, D 2.25 (squared metres).
  auto kept = tomg.kept({0, 0, 0, 0});
  ASSERT_EQ(kept.size(), 3u);
  EXPECT_FLOAT_EQ(kept[0].confidence, 0.5f);
  EXPECT_FLOAT_EQ(kept[1].confidence, 0.9f);
  EXPECT_FLOAT_EQ(kept[2].confidence, 0.7f);
  // From (0, 1.5): D 0, C 1.25, B 1.0625, A 1.5625: keeps B, C, D.
  kept = tomg.kept({0, 1.5f, 0, 0});
  ASSERT_EQ(kept.size(), 3u);
  EXPECT_FLOAT_EQ(kept[0].confidence, 0.9f);
  EXPECT_FLOAT_EQ(kept[2].confidence, 0.8f);
  EXPECT_EQ(tomg.visited().size(), 4u);
}

TEST(Tomg, FeaturesAreZeroFilled) {
  Tomg tomg(5, 0.4f, TomgKeep::LatestInPath);
  EXPECT_TRUE(tomg.observe(node(0.9f, 1, 2, 90, 30)));
  EXPECT_TRUE(tomg.observe(node(0.6f, 0, 0)));
  int valid = -1;
  const auto f = tomg.features({0.5f, -1, 45, 0}, true, &valid);
  EXPECT_EQ(valid, 2);
  ASSERT_EQ(f.size(), 5u * 11u);
  for (std::size_t i = 2 * 11; i < f.size(); ++i) EXPECT_EQ(f[i], 0.0f) << i;
  EXPECT_FLOAT_EQ(f[4], 0.9f);
  EXPECT_FLOAT_EQ(f[11 + 4], 0.6f);
  int none = -1;
  Tomg empty(5, 0.4f, TomgKeep::LatestInPath);
  for (float v : empty.features({}, true, &none)) EXPECT_EQ(v, 0.0f);
  EXPECT_EQ(none, 0);
}

// Object and image memories: the same nodes, each row the 11 values with the
// box and confidence zeroed, then the node's stored feature.
TEST(Tomg, FeatureMemoryRowsCarryTheStoredFeatureInsteadOfTheBox) {
  Tomg tomg(3, 0.4f, TomgKeep::LatestInPath, 2);
  auto a = node(0.9f, 1, 2, 90, 30);
  a.feature = {7.0f, 8.0f};
  auto below = node(0.3f, 5, 5);
  below.feature = {1.0f, 1.0f};
  EXPECT_TRUE(tomg.observe(a));
  EXPECT_FALSE(tomg.observe(below));  // the TOMG's filter: not kept
  int valid = -1;
  const auto f = tomg.features({0.5f, -1, 45, 0}, true, &valid);
  EXPECT_EQ(valid, 1);
  ASSERT_EQ(f.size(), 3u * 13u);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(f[i], 0.0f) << i;  // box and confidence not stored
  const auto ego = egocentric_features(a, {0.5f, -1, 45, 0});
  for (int i = 5; i < 11; ++i) EXPECT_FLOAT_EQ(f[i], ego[i]) << i;  // the pose, as the TOMG's
  EXPECT_EQ(f[11], 7.0f);
  EXPECT_EQ(f[12], 8.0f);
  for (std::size_t i = 13; i < f.size(); ++i) EXPECT_EQ(f[i], 0.0f) << i;
}

TEST(Tomg, EgocentricTransformByHand) {
  // Node at (1, 2), rotation 90, horizon 30; current (0.5, -1), rotation 45, horizon 0.
  const auto e = egocentric_features(node(0.9f, 1, 2, 90, 30), {0.5f, -1, 45, 0});
  const float s45 = std::sqrt(0.5f);
  const std::array<float, 11> want = {
      0.1f, 0.2f, 0.3f, 0.4f, 0.9f, 0.5f, 3.0f, s45, s45, 0.5f, std::sqrt(3.0f) / 2};
  for (int i = 0; i < 11; ++i) EXPECT_NEAR(e[i], want[i], 1e-6) << i;
  // Behind and to the right: rotation -135 degrees away.
  const auto b = egocentric_features(node(0.5f, 0, 0, 0, 0), {0, 0, 135, 30});
  EXPECT_NEAR(b[7], -s45, 1e-6);
  EXPECT_NEAR(b[8], -s45, 1e-6);
  EXPECT_NEAR(b[9], -0.5f, 1e-6);
  const auto s = start_frame_features(node(0.9f, 1, 2, 90, 30));
  EXPECT_FLOAT_EQ(s[5], 1);
  EXPECT_FLOAT_EQ(s[6], 2);
  EXPECT_NEAR(s[7], 1, 1e-6);
  EXPECT_NEAR(s[8], 0, 1e-6);
}

TEST(Tomg, CirclePaddingWrapsOverValidNodesOnly) {
  // L = 5 slots, 3 valid. Dilation 1 at node 0 reads node 2 on the left (the
  // authors' code reads slot 4, a zero-filled one).
  EXPECT_EQ(conv_source_node(0, -1, 1, 3, true), 2);
  EXPECT_EQ(conv_source_node(0, 0, 1, 3, true), 0);
  EXPECT_EQ(conv_source_node(0, 1, 1, 3, true), 1);
  EXPECT_EQ(conv_source_node(2, 1, 1, 3, true), 0);
  // Dilation 2: (0 - 2) mod 3 = 1, (1 + 2) mod 3 = 0.
  EXPECT_EQ(conv_source_node(0, -1, 2, 3, true), 1);
  EXPECT_EQ(conv_source_node(0, 1, 2, 3, true), 2);
  EXPECT_EQ(conv_source_node(1, 1, 2, 3, true), 0);
  EXPECT_EQ(conv_source_node(1, -1, 2, 3, true), 2);
  // One valid node: every tap reads it.
  EXPECT_EQ(conv_source_node(0, -1, 2, 1, true), 0);
  EXPECT_EQ(conv_source_node(0, 1, 1, 1, true), 0);
  // Zero padding and invalid centres.
  EXPECT_EQ(conv_source_node(0, -1, 1, 3, false), -1);
  EXPECT_EQ(conv_source_node(2, 1, 1, 3, false), -1);
  EXPECT_EQ(conv_source_node(1, 1, 1, 3, false), 2);
  EXPECT_EQ(conv_source_node(3, 0, 1, 3, true), -1);
  EXPECT_EQ(conv_source_node(0, 0, 1, 0, true), -1);
}

}  // namespace
}  // namespace datnav::dat
