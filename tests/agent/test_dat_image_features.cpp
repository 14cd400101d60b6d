#include "datnav/dat/image_features.h"

#include <gtest/gtest.h>

namespace datnav::dat {
namespace {

std::vector<std::uint8_t> image(int w, int h, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w) * h * 3);
  for (std::size_t i = 0; i < rgb.size(); i += 3) {
    rgb[i] = r;
    rgb[i + 1] = g;
    rgb[i + 2] = b;
  }
  return rgb;
}

TEST(CellColourFeatures, ShapeDeterminismAndContent) {
  const auto red = image(30, 20, 255, 0, 0), blue = image(30, 20, 0, 0, 255);
  const auto a = cell_colour_features(red.data(), 30, 20, 16, 7);
  ASSERT_EQ(a.size(), 16u * 49u);
  EXPECT_EQ(a, cell_colour_features(red.data(), 30, 20, 16, 7));
  EXPECT_NE(a, cell_colour_features(blue.data(), 30, 20, 16, 7));
  for (float v : a) EXPECT_GE(v, 0.0f);
  // A uniform image gives the same features in every cell.
  for (int c = 0; c < 16; ++c) {
    for (int cell = 1; cell < 49; ++cell) EXPECT_FLOAT_EQ(a[c * 49 + cell], a[c * 49]);
  }
  // Left half red, right half blue: left and right cells differ.
  auto split = red;
  for (int y = 0; y < 20; ++y) {
    for (int x = 15; x < 30; ++x) {
      split[(y * 30 + x) * 3] = 0;
      split[(y * 30 + x) * 3 + 2] = 255;
    }
  }
  const auto s = cell_colour_features(split.data(), 30, 20, 16, 7);
  bool differs = false;
  for (int c = 0; c < 16; ++c) differs |= s[c * 49] != s[c * 49 + 6];
  EXPECT_TRUE(differs);
}

TEST(CellColourFeatures, NoImageGivesZeros) {
  for (float v : cell_colour_features(nullptr, 0, 0, 8, 7)) EXPECT_EQ(v, 0.0f);
}

}  // namespace
}  // namespace datnav::dat
