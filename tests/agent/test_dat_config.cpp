#include "datnav/dat/config.h"

#include <gtest/gtest.h>

namespace datnav::dat {
namespace {

TEST(DatConfig, PresetsHaveThePaperAndCpuSizes) {
  auto paper = preset_config("paper");
  ASSERT_TRUE(paper.ok());
  EXPECT_EQ(paper->image_channels, 512);
  EXPECT_EQ(paper->image_grid, 7);
  EXPECT_EQ(paper->lstm_hidden, 512);
  EXPECT_EQ(paper->object_dim(), 262);  // 256 + 4 + 1 + 1, as the authors' code
  EXPECT_EQ(paper->image_attention_heads, 8);
  EXPECT_EQ(paper->image_attention_hidden, 512);
  EXPECT_EQ(paper->tomg_length, 27);
  EXPECT_FLOAT_EQ(paper->tomg_confidence, 0.4f);
  EXPECT_FLOAT_EQ(paper->association_confidence, 0.6f);
  EXPECT_FLOAT_EQ(paper->nav_dropout, 0.3f);
  EXPECT_EQ(paper->implicit_nodes, 3);
  auto cpu = preset_config("cpu");
  ASSERT_TRUE(cpu.ok());
  EXPECT_LT(cpu->lstm_hidden, paper->lstm_hidden);
  EXPECT_LT(cpu->image_channels, paper->image_channels);
  auto bad = preset_config("gpu");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("gpu"), std::string::npos);
}

TEST(DatConfig, AblationRowsFollowTheTable) {
  // Columns: Associate, Pretrain, TOMG, Egocentric, TAMSA, AF, LN.
  const bool table[9][7] = {{0, 0, 0, 0, 0, 0, 0}, {1, 0, 0, 0, 0, 0, 0}, {1, 1, 0, 0, 0, 0, 0},
                            {1, 1, 1, 0, 0, 0, 0}, {1, 1, 1, 1, 0, 0, 0}, {1, 1, 1, 0, 1, 0, 0},
                            {1, 1, 1, 1, 1, 0, 0}, {1, 1, 1, 1, 1, 1, 0}, {1, 1, 1, 1, 1, 1, 1}};
  for (int row = 1; row <= 9; ++row) {
    auto c = variant_config("cpu", "ablation-" + std::to_string(row));
    ASSERT_TRUE(c.ok()) << row;
    const bool* want = table[row - 1];
    EXPECT_EQ(c->associate, want[0]) << row;
    EXPECT_EQ(c->pretrain, want[1]) << row;
    EXPECT_EQ(c->tomg, want[2]) << row;
    if (c->tomg) {
      EXPECT_EQ(c->egocentric, want[3]) << row;
      EXPECT_EQ(c->aggregator == Aggregator::Dynamic, want[4]) << row;
    }
    EXPECT_EQ(c->adaptive_fusion, want[5]) << row;
    EXPECT_EQ(c->adaptive_fusion && c->fusion_layer_norm, want[6]) << row;
  }
  EXPECT_FALSE(variant_config("cpu", "ablation-10").ok());
  EXPECT_FALSE(variant_config("cpu", "ablation-x").ok());
}

TEST(DatConfig, TamsaAndStructureVariants) {
  auto a1 = variant_config("cpu", "tamsa-a1");
  ASSERT_TRUE(a1.ok());
  EXPECT_EQ(a1->aggregator, Aggregator::Dynamic);
  EXPECT_FALSE(a1->target_aware || a1->multi_scale || a1->circle_padding);
  auto a4 = variant_config("cpu", "tamsa-a4");
  EXPECT_TRUE(a4->target_aware && a4->multi_scale && !a4->circle_padding);
  auto a5 = variant_config("cpu", "tamsa-a5");
  EXPECT_TRUE(a5->target_aware && a5->multi_scale && a5->circle_padding);
  EXPECT_EQ(variant_config("cpu", "tamsa-transformer")->aggregator, Aggregator::Transformer);
  EXPECT_EQ(variant_config("cpu", "tamsa-tcn")->aggregator, Aggregator::Tcn);
  EXPECT_EQ(variant_config("cpu", "tamsa-avgpool")->aggregator, Aggregator::AveragePool);
  EXPECT_EQ(variant_config("cpu", "partially-separated")->structure, Structure::PartiallySeparated);
  EXPECT_EQ(variant_config("cpu", "completely-separated")->structure,
            Structure::CompletelySeparated);
  EXPECT_EQ(variant_config("cpu", "dat")->image_branch, ImageBranch::Attention);
  auto spatial = variant_config("cpu", "dat-spatial");
  ASSERT_TRUE(spatial.ok());
  EXPECT_EQ(spatial->image_branch, ImageBranch::Spatial);
  EXPECT_TRUE(spatial->associate && spatial->tomg && spatial->adaptive_fusion);
  auto bad = variant_config("cpu", "tamsa-a6");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("tamsa-a5"), std::string::npos);  // lists what is accepted
  for (const auto& name : variant_names()) EXPECT_TRUE(variant_config("paper", name).ok()) << name;
}

TEST(DatConfig, TextRoundTripAndRefusals) {
  auto c = variant_config("cpu", "tamsa-a3");
  ASSERT_TRUE(c.ok());
  c->tomg_confidence = 0.45f;
  c->tomg_keep = TomgKeep::NearestInSpace;
  const auto text = config_to_text(*c);
  auto back = config_from_text(text);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(config_to_text(*back), text);
  EXPECT_FLOAT_EQ(back->tomg_confidence, 0.45f);
  EXPECT_EQ(back->tomg_keep, TomgKeep::NearestInSpace);
  EXPECT_EQ(back->variant, "tamsa-a3");

  auto unknown = config_from_text(text + "colour=blue\n");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.error().message.find("colour"), std::string::npos);
  std::string missing = text;
  missing.erase(missing.find("lstm_hidden="), missing.find('\n', missing.find("lstm_hidden=")) -
                                                  missing.find("lstm_hidden=") + 1);
  auto m = config_from_text(missing);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.error().message.find("lstm_hidden"), std::string::npos);
  std::string bad = text;
  bad.replace(bad.find("lstm_hidden=") + 12, 3, "abc");
  auto b = config_from_text(bad);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.error().message.find("lstm_hidden"), std::string::npos);
}

// A run's config.txt: the model's text, then the schedule's lines.
TEST(DatConfig, ARunsConfigReadsBackWithoutItsSchedule) {
  auto c = variant_config("cpu", "memory-object-20");
  ASSERT_TRUE(c.ok());
  const std::string text = config_to_text(*c) +
                           "actor_critic_updates=800\ncheckpoint_every=50\nvalidate_every=100\n"
                           "log_every=10\n";
  auto back = run_config_from_text(text);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(config_to_text(*back), config_to_text(*c));
  EXPECT_EQ(run_schedule_keys(),
            (std::vector<std::string>{"actor_critic_updates", "checkpoint_every", "validate_every",
                                      "log_every"}));
  // Only those four keys are left out: anything else still fails by name,
  // and a model key that merely starts like one is kept.
  auto other = run_config_from_text(text + "learning_rate=0.1\n");
  ASSERT_FALSE(other.ok());
  EXPECT_NE(other.error().message.find("learning_rate"), std::string::npos);
  auto prefix = run_config_from_text(text + "log_everything=1\n");
  ASSERT_FALSE(prefix.ok());
  EXPECT_NE(prefix.error().message.find("log_everything"), std::string::npos);
  EXPECT_FALSE(run_config_from_text("actor_critic_updates=800\n").ok());  // no model at all
}

TEST(DatConfig, TargetSetSizesTheCategoriesAndOldCheckpointsAreAi2thor) {
  DatConfig c;
  EXPECT_EQ(c.target_set, "ai2thor");
  EXPECT_EQ(c.num_categories(), 22);
  c.target_set = "robothor";
  EXPECT_EQ(c.num_categories(), 13);
  const auto text = config_to_text(c);
  EXPECT_NE(text.find("target_set=robothor\n"), std::string::npos);
  auto back = config_from_text(text);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->target_set, "robothor");
  // A checkpoint's config from before target sets: no key, the paper's 22.
  std::string old = text;
  old.erase(old.find("target_set="), std::string("target_set=robothor\n").size());
  auto legacy = config_from_text(old);
  ASSERT_TRUE(legacy.ok()) << legacy.error().message;
  EXPECT_EQ(legacy->target_set, "ai2thor");
  EXPECT_EQ(legacy->num_categories(), 22);
  c.target_set = "mp3d";
  auto bad = validate_config(c);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("unknown target_set 'mp3d' (expected ai2thor, robothor)"),
            std::string::npos)
      << bad.error().message;
}

// The image branch is saved; a checkpoint from before it reads the image by attention.
TEST(DatConfig, ImageBranchRoundTripsAndOldCheckpointsUseAttention) {
  auto c = variant_config("cpu", "dat-spatial");
  ASSERT_TRUE(c.ok());
  const auto text = config_to_text(*c);
  EXPECT_NE(text.find("image_branch=spatial\n"), std::string::npos) << text;
  auto back = config_from_text(text);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->image_branch, ImageBranch::Spatial);
  std::string old = text;
  old.erase(old.find("image_branch="), std::string("image_branch=spatial\n").size());
  auto legacy = config_from_text(old);
  ASSERT_TRUE(legacy.ok()) << legacy.error().message;
  EXPECT_EQ(legacy->image_branch, ImageBranch::Attention);
  std::string bad = text;
  bad.replace(bad.find("image_branch=spatial"), 20, "image_branch=pixels");
  auto refused = config_from_text(bad);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("image_branch"), std::string::npos);
}

TEST(DatConfig, MemoryVariantsStoreTheirFeatureForLNodes) {
  auto object = variant_config("cpu", "memory-object-20");
  ASSERT_TRUE(object.ok()) << object.error().message;
  EXPECT_EQ(object->memory_feature, MemoryFeature::Object);
  EXPECT_EQ(object->tomg_length, 20);
  // cpu preset: 22 rows of 16 + 6 values; image 32 x 7 x 7.
  EXPECT_EQ(object->memory_feature_values(), 22 * 22);
  EXPECT_EQ(object->memory_node_inputs(), 11 + 22 * 22);
  EXPECT_EQ(object->memory_bytes_per_agent(), 20 * (4 + 22 * 22) * 4);
  auto image = variant_config("cpu", "memory-image-40");
  ASSERT_TRUE(image.ok());
  EXPECT_EQ(image->memory_feature_values(), 32 * 49);
  EXPECT_EQ(image->memory_bytes_per_agent(), 40 * (4 + 32 * 49) * 4);
  auto tomg = variant_config("cpu", "memory-tomg-10");
  ASSERT_TRUE(tomg.ok());
  EXPECT_EQ(tomg->memory_feature_values(), 0);
  EXPECT_EQ(tomg->memory_bytes_per_agent(), 10 * 9 * 4);
  // Everything but L is DAT's.
  auto dat = variant_config("cpu", "dat");
  DatConfig same = *tomg;
  same.tomg_length = dat->tomg_length;
  same.variant = dat->variant;
  EXPECT_EQ(config_to_text(same), config_to_text(*dat));
  for (const char* bad : {"memory-pixels-10", "memory-object-0", "memory-object-201",
                          "memory-object", "memory-image-x"}) {
    auto refused = variant_config("cpu", bad);
    ASSERT_FALSE(refused.ok()) << bad;
    EXPECT_NE(refused.error().message.find("memory-FEATURE-L"), std::string::npos) << bad;
  }
}

TEST(DatConfig, MemoryFeatureRoundTripsAndIsLeftOutForTheTomg) {
  auto object = variant_config("cpu", "memory-object-20");
  ASSERT_TRUE(object.ok());
  const auto text = config_to_text(*object);
  EXPECT_NE(text.find("memory_feature=object\n"), std::string::npos) << text;
  auto back = config_from_text(text);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->memory_feature, MemoryFeature::Object);
  // The TOMG's configs read as before the field (checkpoints, run keys).
  auto dat = variant_config("cpu", "dat");
  EXPECT_EQ(config_to_text(*dat).find("memory_feature"), std::string::npos);
  auto legacy = config_from_text(config_to_text(*dat));
  ASSERT_TRUE(legacy.ok());
  EXPECT_EQ(legacy->memory_feature, MemoryFeature::Tomg);
  std::string bad = text;
  bad.replace(bad.find("memory_feature=object"), 21, "memory_feature=pixel");
  auto refused = config_from_text(bad);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("memory_feature"), std::string::npos);
}

TEST(DatConfig, ValidationNamesTheField) {
  DatConfig c;
  c.image_attention_heads = 7;
  auto v = validate_config(c);
  ASSERT_FALSE(v.ok());
  EXPECT_NE(v.error().message.find("image_attention_heads"), std::string::npos);
  c = DatConfig{};
  c.lstm_hidden = 0;
  EXPECT_FALSE(validate_config(c).ok());
  EXPECT_TRUE(validate_config(DatConfig{}).ok());
}

}  // namespace
}  // namespace datnav::dat
