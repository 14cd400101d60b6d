// datnav_experiments' tables: the rows each paper table trains.
#include "datnav/experiments/tables.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "datnav/dat/config.h"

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

TEST(Tables, MemoryRowsAreEveryFeatureAtEveryLength) {
  const auto rows = table_rows("memory");
  ASSERT_EQ(rows.size(), 3 * memory_lengths().size());
  EXPECT_EQ(memory_lengths(), (std::vector<int>{10, 20, 27, 40}));
  EXPECT_EQ(rows[0].name, "TOMG 10 nodes");
  EXPECT_EQ(rows[0].variant, "memory-tomg-10");
  EXPECT_EQ(rows[2].variant, "dat");  // TOMG at DAT's L = 27 is DAT's run
  EXPECT_EQ(rows[4].name, "Object 10 nodes");
  EXPECT_EQ(rows.back().variant, "memory-image-40");
}

// A committed run folder by hand: the config's memory and the RL rows' rate.
TEST(Tables, RunFactsReadTheTrainingRecordBesideTheRecords) {
  namespace fs = std::filesystem;
  const auto dir = fs::temp_directory_path() / ("datnav_run_facts_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "runs" / "memory-object-20-seed1");
  std::ofstream(dir / "memory-object-20-seed1.jsonl.gz") << "x";
  auto config = dat::variant_config("cpu", "memory-object-20");
  ASSERT_TRUE(config.ok());
  // As datnav train writes it: the model's config, then the schedule.
  std::ofstream(dir / "runs" / "memory-object-20-seed1" / "config.txt")
      << dat::config_to_text(*config)
      << "actor_critic_updates=800\ncheckpoint_every=50\nvalidate_every=100\nlog_every=10\n";
  std::ofstream(dir / "runs" / "memory-object-20-seed1" / "log.csv")
      << "update,phase,loss,policy_loss,value_loss,entropy,imitation_accuracy,episodes,"
         "episode_return,episode_success,validation_sr,env_steps,steps_per_second,elapsed_s\n"
      << "10,imitation,1,-1,-1,-1,0.1,0,0,-1,-1,320,50.0,6.4\n"
      << "20,actor-critic,1,0,0,1,-1,5,0,0,-1,20000,999.0,10.0\n"
      << "30,actor-critic,1,0,0,1,-1,5,0,0,-1,40000,999.0,14.0\n";
  auto facts = run_facts((dir / "memory-object-20-seed1.jsonl.gz").string());
  ASSERT_TRUE(facts.ok()) << facts.error().message;
  EXPECT_EQ(facts->memory_bytes, 20 * (4 + 22 * 22) * 4);
  EXPECT_DOUBLE_EQ(facts->steps_per_second, 20000.0 / 4.0);  // (40000 - 20000) / (14 - 10)
  // reproduce's layout: OUT/results/RUN.jsonl, OUT/runs/RUN/.
  fs::create_directories(dir / "results");
  std::ofstream(dir / "results" / "memory-object-20-seed1.jsonl") << "x";
  auto up = run_facts((dir / "results" / "memory-object-20-seed1.jsonl").string());
  ASSERT_TRUE(up.ok()) << up.error().message;
  EXPECT_EQ(up->memory_bytes, facts->memory_bytes);
  // A missing record is named.
  auto missing = run_facts((dir / "dat-seed1.jsonl.gz").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("runs/dat-seed1"), std::string::npos);
  std::ofstream(dir / "runs" / "memory-object-20-seed1" / "log.csv") << "not,a,log\n";
  auto bad = run_facts((dir / "memory-object-20-seed1.jsonl.gz").string());
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("log.csv"), std::string::npos);
  fs::remove_all(dir);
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
