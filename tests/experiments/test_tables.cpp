// datnav_experiments' tables: the rows each paper table trains.
#include "datnav/experiments/tables.h"

#include <gtest/gtest.h>

#include <set>

namespace datnav {
namespace {

std::vector<std::string> variants(const std::string& table) {
  std::vector<std::string> v;
  for (const auto& r : table_rows(table)) v.push_back(r.variant);
  return v;
}

TEST(Tables, RowsInThePapersOrder) {
  EXPECT_EQ(variants("sota"), (std::vector<std::string>{"", "ablation-1", "ablation-3", "dat"}));
  EXPECT_EQ(table_rows("sota")[2].name, "DOA");
  EXPECT_EQ(variants("robothor"), (std::vector<std::string>{"", "ablation-1", "dat"}));
  EXPECT_EQ(variants("phase"), (std::vector<std::string>{"ablation-1", "ablation-3", "dat"}));
  EXPECT_EQ(table_rows("ablation").size(), 9u);
  EXPECT_EQ(table_rows("tamsa").size(), 8u);
  EXPECT_EQ(table_rows("structures").size(), 3u);
  EXPECT_EQ(table_rows("ablation")[4].name, "Row 5");
  EXPECT_EQ(table_rows("ablation")[4].variant, "ablation-5");
}

// DAT is one variant in every table, so one run's records serve them all.
TEST(Tables, DatIsOneVariantEverywhere) {
  for (const char* t : {"sota", "robothor", "phase", "ablation", "tamsa", "structures"}) {
    const auto v = variants(t);
    EXPECT_EQ(v.back(), "dat") << t;
    EXPECT_EQ(std::set<std::string>(v.begin(), v.end()).size(), v.size()) << t << ": a repeat";
  }
  EXPECT_EQ(variants("ablation")[0], "ablation-1");
  EXPECT_EQ(variants("ablation")[2], "ablation-3");
}

TEST(Tables, Budgets) {
  const TrainingBudget quick = training_budget("quick");
  EXPECT_EQ(quick.preset, "cpu");
  EXPECT_EQ(quick.imitation_updates, 600);
  EXPECT_EQ(quick.updates, 800);
  EXPECT_EQ(quick.envs, 64);
  EXPECT_EQ(quick.rollout, 32);
  EXPECT_EQ(quick.val_every, 100);
  const TrainingBudget paper = training_budget("paper");
  EXPECT_EQ(paper.preset, "paper");
  EXPECT_EQ(paper.imitation_updates, 5000);
  EXPECT_EQ(paper.updates, 40000);
  EXPECT_EQ(paper.val_every, 2000);
}

}  // namespace
}  // namespace datnav
