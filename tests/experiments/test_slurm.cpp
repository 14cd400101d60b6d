// The Slurm scripts of `datnav submit` (slurm.h): quoting, the checks, the
// scripts' texts against hand-written ones, and writing them.
#include "datnav/experiments/slurm.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "test_files.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;

const SlurmCommand kEval{"eval", {"--scenes", "--cache", "--episodes"}, "--workers"};
const SlurmCommand kReproduce{"reproduce", {}, "--parallel", true, false, 2};

TEST(Slurm, ShellQuoteLeavesPlainWordsAndClosesQuotes) {
  EXPECT_EQ(shell_quote("lib/bathroom_01"), "lib/bathroom_01");
  EXPECT_EQ(shell_quote("--seed=3,4:5+@%"), "--seed=3,4:5+@%");
  EXPECT_EQ(shell_quote(""), "''");
  EXPECT_EQ(shell_quote("a b"), "'a b'");
  EXPECT_EQ(shell_quote("it's"), "'it'\\''s'");
  EXPECT_EQ(shell_quote("$HOME"), "'$HOME'");
}

TEST(Slurm, SplitEqualsSplitsLongOptionsOnly) {
  EXPECT_EQ(split_equals({"--out=a=b", "-o=x", "k=v", "--flag"}),
            (std::vector<std::string>{"--out", "a=b", "-o=x", "k=v", "--flag"}));
}

TEST(Slurm, TheChecksNameWhatSubmitSetsItself) {
  SlurmOptions o;
  o.shards = 2;
  EXPECT_TRUE(check_slurm_args(kEval, o, {"--agent", "random", "--out", "r.jsonl"}).ok());
  auto shard = check_slurm_args(kEval, o, {"--out", "r.jsonl", "--shard", "0/2"});
  ASSERT_FALSE(shard.ok());
  EXPECT_EQ(shard.error().message,
            "datnav submit eval: --shard is set for each array task by submit; leave it out of "
            "the command");
  auto quiet = check_slurm_args(kEval, o, {"--out", "r.jsonl", "--quiet"});
  ASSERT_FALSE(quiet.ok());
  EXPECT_NE(quiet.error().message.find("--quiet is set for each job by submit"), std::string::npos);
  auto no_out = check_slurm_args(kEval, o, {"--agent", "random"});
  ASSERT_FALSE(no_out.ok());
  EXPECT_EQ(no_out.error().message, "datnav submit eval: the command needs --out");
  o.node_local = true;
  EXPECT_TRUE(check_slurm_args(kEval, o, {"--out", "r.jsonl"}).ok());
  auto shared = check_slurm_args(kReproduce, o, {"--out", "rep"});
  ASSERT_FALSE(shared.ok());
  EXPECT_NE(shared.error().message.find("--node-local is not possible"), std::string::npos);
}

TEST(Slurm, AnEvalArrayAndItsMergeByHand) {
  SlurmOptions o;
  o.shards = 3;
  o.time = "1:00:00";
  o.scripts = "/s";
  o.sbatch_options = {"--account=nav"};
  const std::vector<std::string> args = {"--scenes",  "lib", "--agent", "dat:a b.pt",
                                         "--workers", "4",   "--out",   "/r/run.jsonl"};
  const SlurmScripts s = slurm_scripts(kEval, o, args, "/w", "/bin/datnav", "today");
  EXPECT_EQ(s.folder, "/s");
  EXPECT_EQ(s.prepare, "");
  ASSERT_EQ(s.files.size(), 3u);
  EXPECT_EQ(s.files[0].first, "/s/array.sbatch");
  EXPECT_EQ(s.files[0].second,
            "#!/bin/bash\n"
            "# Written by `datnav submit eval` on today.\n"
            "# One array task per shard; merge.sbatch runs once all of them succeeded.\n"
            "#SBATCH --job-name=datnav-eval\n"
            "#SBATCH --array=0-2\n"
            "#SBATCH --chdir=/w\n"
            "#SBATCH --output=/s/logs/shard-%a.log\n"
            "#SBATCH --cpus-per-task=4\n"
            "#SBATCH --time=1:00:00\n"
            "#SBATCH --account=nav\n"
            "set -euo pipefail\n"
            "i=${SLURM_ARRAY_TASK_ID:?run this script with sbatch}\n"
            "DATNAV=/bin/datnav\n"
            "export LP_NUM_THREADS=${LP_NUM_THREADS:-1}\n"
            "\"$DATNAV\" eval --scenes lib --agent 'dat:a b.pt' --workers 4 --shard \"$i/3\" "
            "--out /r/run.shard-\"$i\"-of-3.jsonl --resume --quiet\n");
  EXPECT_EQ(s.files[1].first, "/s/merge.sbatch");
  EXPECT_EQ(s.files[1].second,
            "#!/bin/bash\n"
            "# Written by `datnav submit eval` on today.\n"
            "# Runs after every task of the array succeeded (sbatch --dependency=afterok).\n"
            "#SBATCH --job-name=datnav-eval-merge\n"
            "#SBATCH --chdir=/w\n"
            "#SBATCH --output=/s/logs/merge.log\n"
            "#SBATCH --cpus-per-task=1\n"
            "#SBATCH --time=1:00:00\n"
            "#SBATCH --account=nav\n"
            "set -euo pipefail\n"
            "DATNAV=/bin/datnav\n"
            "shards=()\n"
            "for i in $(seq 0 2); do shards+=(/r/run.shard-\"$i\"-of-3.jsonl); done\n"
            "\"$DATNAV\" metrics \"${shards[@]}\" | tee /r/run.metrics.txt\n"
            "\"$DATNAV\" metrics \"${shards[@]}\" --json > /r/run.metrics.json\n");
  EXPECT_EQ(s.files[2].first, "/s/submit.sh");
  EXPECT_EQ(s.files[2].second,
            "#!/bin/bash\n"
            "# Submits the array and its merge job: bash /s/submit.sh\n"
            "set -euo pipefail\n"
            "array=$(sbatch --parsable /s/array.sbatch)\n"
            "array=${array%%;*}\n"
            "merge=$(sbatch --parsable --dependency=afterok:$array /s/merge.sbatch)\n"
            "merge=${merge%%;*}\n"
            "echo \"submitted array job $array (3 tasks) and merge job $merge; logs in "
            "/s/logs\"\n");
}

TEST(Slurm, NodeLocalCopiesTheInputsAndRunsOnTheCopies) {
  SlurmOptions o;
  o.shards = 2;
  o.node_local = true;
  o.scripts = "/s";
  const std::vector<std::string> args = {"--cache", "/data/my cache", "--episodes", "/e/t.json.gz",
                                         "--agent", "random",         "--out",      "/r/x.jsonl"};
  const std::string array = slurm_scripts(kEval, o, args, "/w", "/d", "now").files[0].second;
  EXPECT_NE(array.find("cp -a -- '/data/my cache' \"$node_dir/0-my cache\"\n"
                       "cp -a -- /e/t.json.gz \"$node_dir/1-t.json.gz\"\n"),
            std::string::npos)
      << array;
  EXPECT_NE(array.find("\"$DATNAV\" eval --cache \"$node_dir/0-my cache\" --episodes "
                       "\"$node_dir/1-t.json.gz\" --agent random --shard \"$i/2\""),
            std::string::npos)
      << array;
  EXPECT_NE(array.find("trap 'rm -rf \"$node_dir\"' EXIT\n"), std::string::npos);
}

TEST(Slurm, AReproductionPreparesFirstAndMergesWithTheSameCommand) {
  SlurmOptions o;
  o.shards = 2;
  o.mem = "8G";
  o.scripts = "/s";
  const std::vector<std::string> args = {"--table", "sota", "--out", "rep"};
  const SlurmScripts s = slurm_scripts(kReproduce, o, args, "/w", "/d", "now");
  ASSERT_EQ(s.files.size(), 4u);
  EXPECT_EQ(s.files[0].first, "/s/prepare.sbatch");
  const std::string& prepare = s.files[0].second;
  EXPECT_NE(prepare.find("#SBATCH --cpus-per-task=2\n#SBATCH --mem=8G\n"), std::string::npos)
      << prepare;  // reproduce's default --parallel 2; the preparation gets --mem
  EXPECT_NE(prepare.find("\"$DATNAV\" reproduce --table sota --out rep --prepare-only\n"),
            std::string::npos);
  const std::string& array = s.files[1].second;
  EXPECT_NE(array.find("\"$DATNAV\" reproduce --table sota --shard \"$i/2\" --out rep\n"),
            std::string::npos)
      << array;  // no --resume, no --quiet: reproduce has neither
  const std::string& merge = s.files[2].second;
  EXPECT_NE(merge.find("#SBATCH --cpus-per-task=2\n"), std::string::npos);
  EXPECT_EQ(merge.find("--mem"), std::string::npos);
  EXPECT_NE(merge.find("\"$DATNAV\" reproduce --table sota --out rep\n"), std::string::npos);
  const std::string& chain = s.files[3].second;
  EXPECT_NE(chain.find("prepare=$(sbatch --parsable /s/prepare.sbatch)\nprepare=${prepare%%;*}\n"
                       "array=$(sbatch --parsable --dependency=afterok:$prepare "
                       "/s/array.sbatch)\n"),
            std::string::npos)
      << chain;
  o.cpus_per_task = 5;
  EXPECT_NE(slurm_scripts(kReproduce, o, args, "/w", "/d", "now")
                .files[1]
                .second.find("#SBATCH --cpus-per-task=5\n"),
            std::string::npos);
}

TEST(Slurm, WritingGivesExecutableScriptsBashCanParseAndRefusesAnExistingEvalOut) {
  const fs::path dir = fs::temp_directory_path() / ("datnav_slurm_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  SlurmOptions o;
  o.shards = 2;
  o.datnav = "/opt/datnav";
  const std::string out = (dir / "r.jsonl").string();
  const std::vector<std::string> args = {"--agent", "random", "--out", out};
  auto written = write_slurm_scripts(kEval, o, args);
  ASSERT_TRUE(written.ok()) << written.error().message;
  EXPECT_EQ(written->folder, out + ".slurm");
  EXPECT_TRUE(fs::is_directory(out + ".slurm/logs"));
  for (const auto& [path, text] : written->files) {
    EXPECT_EQ(testing::file_text(path), text);
    EXPECT_EQ(fs::status(path).permissions(), fs::perms::owner_all | fs::perms::group_read |
                                                  fs::perms::group_exec | fs::perms::others_read |
                                                  fs::perms::others_exec);
    EXPECT_EQ(std::system(("bash -n '" + path + "'").c_str()), 0) << path;
    if (path != written->submit) EXPECT_NE(text.find("DATNAV=/opt/datnav\n"), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(written->array + ".tmp"));
  testing::write_file(out, "{}\n");
  auto refused = write_slurm_scripts(kEval, o, args);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().message,
            out + ": already exists; the shards are written beside it, as r.shard-I-of-N.jsonl");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace datnav
