#include "datnav/dat/model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "datnav/dat/tomg.h"
#include "test_files.h"

namespace datnav::dat {
namespace {

// Rows of the default (ai2thor) target set, which these models use.
constexpr int kCategories22 = 22;

// A batch of three agents: one still searching (empty TOMG), one with two
// nodes, one with a full TOMG; different targets and previous actions.
std::vector<StepInput> make_inputs(const DatConfig& c, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<StepInput> batch(3);
  const int valid[3] = {0, 2, c.tomg_length};
  const int targets[3] = {0, 9, 21};
  for (int i = 0; i < 3; ++i) {
    auto& in = batch[i];
    in.image.resize(c.image_dim());
    for (auto& v : in.image) v = u(rng);
    in.objects.resize(kCategories22 * c.object_dim());
    for (auto& v : in.objects) v = u(rng);  // confidences both sides of 0.6
    in.target = targets[i];
    in.previous_action = static_cast<int>((i + seed) % 7) - 1;  // -1: the first step
    in.tomg.assign(c.tomg_length * kEgoValues, 0.0f);
    for (int k = 0; k < valid[i] * kEgoValues; ++k) in.tomg[k] = 2 * u(rng) - 1;
    in.tomg_valid = valid[i];
  }
  return batch;
}

DatConfig cpu(const std::string& variant) {
  auto c = variant_config("cpu", variant);
  EXPECT_TRUE(c.ok()) << variant;
  return *c;
}

TEST(DatModel, ShapesInEveryVariant) {
  for (const auto& variant : variant_names()) {
    const auto c = cpu(variant);
    auto model = DatModel::create(c, 1);
    ASSERT_TRUE(model.ok()) << variant;
    const auto dims = model->dims();
    // The attention branch gives image_attention_out per row; the spatial one
    // and the baseline keep the 7 x 7 map of baseline_image_channels.
    const int image = c.associate && c.image_branch == ImageBranch::Attention
                          ? 22 * c.image_attention_out
                          : c.baseline_image_channels * 49;
    const int search = 22 * c.object_embed + image + 10;
    EXPECT_EQ(dims.search, search) << variant;
    EXPECT_EQ(dims.navigation, c.tomg ? c.nav_hidden : 0) << variant;
    EXPECT_EQ(dims.fusion, c.adaptive_fusion ? c.fusion_out : dims.search + dims.navigation)
        << variant;
    EXPECT_GT(dims.parameters, 0);
    model->reset(3);
    for (int t = 0; t < 2; ++t) {
      const auto out = model->step(make_inputs(c, 7 + t));
      ASSERT_EQ(out.size(), 3u);
      for (const auto& o : out) {
        EXPECT_EQ(static_cast<int>(o.navigation.size()), dims.navigation) << variant;
        for (float l : o.logits) EXPECT_TRUE(std::isfinite(l)) << variant;
        EXPECT_TRUE(std::isfinite(o.value)) << variant;
      }
    }
  }
}

TEST(DatModel, ARobothorModelHasThirteenRowsInEveryVariantAndSavesItsSet) {
  for (const auto& variant : variant_names()) {
    auto c = cpu(variant);
    c.target_set = "robothor";
    auto model = DatModel::create(c, 1);
    ASSERT_TRUE(model.ok()) << variant;
    model->reset(3);
    // The attention branch gives image_attention_out per row; the spatial one
    // and the baseline keep the 7 x 7 map of baseline_image_channels.
    const int image = c.associate && c.image_branch == ImageBranch::Attention
                          ? 13 * c.image_attention_out
                          : c.baseline_image_channels * 49;
    const int search = 13 * c.object_embed + image + 10;
    EXPECT_EQ(model->dims().search, search) << variant;
    std::vector<StepInput> inputs = make_inputs(c, 3);
    for (auto& in : inputs) {
      in.objects.resize(std::size_t(13) * c.object_dim());
      in.target = std::min(in.target, 12);
    }
    const auto out = model->step(inputs);
    ASSERT_EQ(out.size(), 3u) << variant;
    for (const auto& o : out) {
      for (float l : o.logits) EXPECT_TRUE(std::isfinite(l)) << variant;
      EXPECT_TRUE(std::isfinite(o.value)) << variant;
    }
  }
  auto c = cpu("dat");
  c.target_set = "robothor";
  auto model = DatModel::create(c, 1);
  ASSERT_TRUE(model.ok());
  const auto dir = testing::temp_folder();
  const std::string path = (dir / "robothor.pt").string();
  ASSERT_TRUE(model->save(path).ok());
  auto loaded = DatModel::load(path);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  EXPECT_EQ(loaded->config().target_set, "robothor");
}

TEST(DatModel, PaperPresetShapes) {
  auto c = variant_config("paper", "dat");
  ASSERT_TRUE(c.ok());
  auto model = DatModel::create(*c, 1);
  ASSERT_TRUE(model.ok());
  EXPECT_EQ(model->dims().search, 22 * 49 + 22 * 32 + 10);
  EXPECT_EQ(model->dims().fusion, 512);
  EXPECT_EQ(model->dims().lstm, 512);
  model->reset(3);
  const auto out = model->step(make_inputs(*c, 1));
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].navigation.size(), 32u);
}

TEST(DatModel, NavigationIsZeroWithAnEmptyTomgAndIgnoresEmptySlots) {
  for (const auto& variant : {"dat", "ablation-5", "tamsa-transformer", "tamsa-tcn"}) {
    const auto c = cpu(variant);
    auto model = DatModel::create(c, 2);
    ASSERT_TRUE(model.ok());
    model->set_training(true);
    auto inputs = make_inputs(c, 3);
    model->reset(3);
    const auto out = model->step(inputs);
    for (float v : out[0].navigation) EXPECT_EQ(v, 0.0f) << variant;
    float sum = 0;
    for (float v : out[1].navigation) sum += std::abs(v);
    EXPECT_GT(sum, 0.0f) << variant;
    // Junk in empty slots changes nothing (evaluation mode: no dropout).
    model->set_training(false);
    model->reset(3);
    const auto clean = model->step(inputs);
    for (int i = 0; i < 2; ++i) {
      for (std::size_t k = inputs[i].tomg_valid * kEgoValues; k < inputs[i].tomg.size(); ++k) {
        inputs[i].tomg[k] = 5.0f;
      }
    }
    model->reset(3);
    const auto junk = model->step(inputs);
    for (int i = 0; i < 2; ++i) EXPECT_EQ(clean[i].logits, junk[i].logits) << variant;
  }
}

TEST(DatModel, GradientsReachEveryParameterOfEveryVariant) {
  for (const auto& variant : variant_names()) {
    const auto c = cpu(variant);
    auto model = DatModel::create(c, 5);
    ASSERT_TRUE(model.ok());
    const auto missing =
        model->parameters_without_gradient({make_inputs(c, 11), make_inputs(c, 12)});
    std::string names;
    for (const auto& n : missing) names += n + " ";
    EXPECT_TRUE(missing.empty()) << variant << ": " << names;
    EXPECT_FALSE(model->parameter_names().empty());
  }
}

TEST(DatModel, SameSeedSameOutputsAndLstmCarriesState) {
  const auto c = cpu("dat");
  auto a = DatModel::create(c, 9), b = DatModel::create(c, 9), other = DatModel::create(c, 10);
  const auto inputs = make_inputs(c, 4);
  a->reset(3);
  b->reset(3);
  other->reset(3);
  const auto first = a->step(inputs);
  EXPECT_EQ(first[1].logits, b->step(inputs)[1].logits);
  EXPECT_NE(first[1].value, other->step(inputs)[1].value);
  const auto second = a->step(inputs);  // same input, different LSTM state
  EXPECT_NE(first[1].value, second[1].value);
  a->reset_agent(1);
  const auto again = a->step(inputs);
  EXPECT_EQ(again[1].value, first[1].value);
  EXPECT_NE(again[0].value, first[0].value);
}

TEST(DatModel, SaveLoadGivesIdenticalOutputs) {
  const auto dir = testing::temp_folder();
  for (const auto& variant : {"dat", "ablation-1", "tamsa-transformer"}) {
    const auto c = cpu(variant);
    auto model = DatModel::create(c, 21);
    ASSERT_TRUE(model.ok());
    const auto path = (dir / (std::string(variant) + ".pt")).string();
    auto saved = model->save(path);
    ASSERT_TRUE(saved.ok()) << saved.error().message;
    auto loaded = DatModel::load(path);
    ASSERT_TRUE(loaded.ok()) << loaded.error().message;
    EXPECT_EQ(config_to_text(loaded->config()), config_to_text(c));
    model->reset(3);
    loaded->reset(3);
    for (int t = 0; t < 3; ++t) {
      const auto inputs = make_inputs(c, 30 + t);
      const auto x = model->step(inputs), y = loaded->step(inputs);
      for (int i = 0; i < 3; ++i) {
        EXPECT_EQ(x[i].logits, y[i].logits) << variant;
        EXPECT_EQ(x[i].value, y[i].value) << variant;
      }
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(DatModel, CorruptOrMissingCheckpointsAreRefused) {
  const auto dir = testing::temp_folder();
  const auto missing = DatModel::load((dir / "nothing.pt").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("nothing.pt"), std::string::npos);

  const auto garbage = (dir / "garbage.pt").string();
  std::ofstream(garbage) << "not a checkpoint";
  EXPECT_FALSE(DatModel::load(garbage).ok());

  auto model = DatModel::create(cpu("dat"), 1);
  const auto path = (dir / "model.pt").string();
  ASSERT_TRUE(model->save(path).ok());
  const auto size = std::filesystem::file_size(path);
  std::filesystem::resize_file(path, size / 2);
  const auto truncated = DatModel::load(path);
  ASSERT_FALSE(truncated.ok());
  EXPECT_NE(truncated.error().message.find("model.pt"), std::string::npos);

  DatConfig bad = cpu("dat");
  bad.association_heads = 5;
  const auto refused = DatModel::create(bad, 1);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("association_heads"), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace datnav::dat
