// train_image_encoder (encoder_training.h) on a tiny generated scene set:
// the pretext loss falls, the figures are consistent with the renders, the
// result loads as cnn:FILE, runs are deterministic, bad input is refused.
#include "datnav/dat/encoder_training.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "datnav/dat/image_encoder.h"
#include "datnav/scenes/primitive_room.h"
#include "test_files.h"
#include "tiny_rooms.h"

namespace datnav::dat {
namespace {

namespace fs = std::filesystem;

using testing::tiny_set;
using testing::TinySet;

EncoderTrainingConfig tiny_config() {
  EncoderTrainingConfig c;
  c.channels = 8;
  c.grid = 3;
  c.size = 32;
  c.width = 4;
  c.render_size = 64;
  c.samples = 48;
  c.val_samples = 16;
  c.epochs = 6;
  c.batch = 8;
  c.seed = 1;
  return c;
}

std::string bytes_of(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(EncoderTraining, ShortTrainingLowersThePretextLoss) {
  const auto dir = testing::temp_folder();
  const auto set = tiny_set(dir);
  const auto out = (dir / "enc.pt").string();
  std::vector<std::string> lines;
  auto report = train_image_encoder(set.train, set.val, tiny_config(), out,
                                    [&](const std::string& line) { lines.push_back(line); });
  ASSERT_TRUE(report) << report.error().message;
  EXPECT_EQ(report->train_samples, 48);
  EXPECT_EQ(report->val_samples, 16);
  EXPECT_LT(report->final_loss, report->initial_loss);
  EXPECT_GE(lines.size(), 6u);  // progress: scenes, initial loss, epochs
  // Figures are consistent with their definitions.
  ASSERT_EQ(report->categories.size(), 22u);
  for (const auto& f : report->categories) {
    if (f.val_positives == 0) continue;
    EXPECT_DOUBLE_EQ(f.chance_ap, f.val_positives / 16.0) << f.category;
    EXPECT_GT(f.ap, 0.0);
    EXPECT_LE(f.ap, 1.0);
  }
  EXPECT_GT(report->val_depth_mean_mae_m, 0.0);
  EXPECT_NE(report->summary().find("mAP"), std::string::npos);
  // The file is an encoder of the trained shape.
  auto encoder = make_image_encoder("cnn:" + out, 8, 3);
  ASSERT_TRUE(encoder) << encoder.error().message;
  const std::vector<std::uint8_t> grey(64 * 64 * 3, 90);
  EXPECT_EQ((*encoder)->encode(grey.data(), 64, 64).size(), 72u);
}

TEST(EncoderTraining, TheSameSeedGivesTheSameEncoder) {
  const auto dir = testing::temp_folder();
  const auto set = tiny_set(dir);
  auto c = tiny_config();
  c.epochs = 2;
  c.samples = 24;
  c.val_samples = 8;
  auto a = train_image_encoder(set.train, set.val, c, (dir / "a.pt").string());
  auto b = train_image_encoder(set.train, set.val, c, (dir / "b.pt").string());
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->final_loss, b->final_loss);
  auto ea = make_image_encoder("cnn:" + (dir / "a.pt").string(), 8, 3);
  auto eb = make_image_encoder("cnn:" + (dir / "b.pt").string(), 8, 3);
  ASSERT_TRUE(ea && eb);
  std::vector<std::uint8_t> rgb(50 * 50 * 3);
  for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<std::uint8_t>(i * 31);
  EXPECT_EQ((*ea)->encode(rgb.data(), 50, 50), (*eb)->encode(rgb.data(), 50, 50));
  c.seed = 2;
  auto other = train_image_encoder(set.train, set.val, c, (dir / "c.pt").string());
  ASSERT_TRUE(other);
  EXPECT_NE(bytes_of(dir / "a.pt"), bytes_of(dir / "c.pt"));
}

TEST(EncoderTraining, BadInputIsRefused) {
  const auto dir = testing::temp_folder();
  const auto set = tiny_set(dir);
  const auto c = tiny_config();
  const auto out = (dir / "enc.pt").string();
  auto r = train_image_encoder({}, set.val, c, out);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("no training scene"), std::string::npos);
  r = train_image_encoder(set.train, {}, c, out);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("no validation scene"), std::string::npos);
  const auto missing = (dir / "no_such_scene").string();
  r = train_image_encoder({missing}, set.val, c, out);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("no_such_scene"), std::string::npos) << r.error().message;
  auto bad = c;
  bad.size = 4;
  r = train_image_encoder(set.train, set.val, bad, out);
  ASSERT_FALSE(r);
  r = train_image_encoder(set.train, set.val, c, (dir / "no_dir" / "enc.pt").string());
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("no_dir"), std::string::npos) << r.error().message;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace datnav::dat
