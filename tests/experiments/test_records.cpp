// datnav_experiments' committed records: keys, digests, publishing, importing.
#include "datnav/experiments/records.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <unistd.h>
#include <filesystem>
#include <fstream>

#include "datnav/render/detector.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() /
           ("datnav_records_" + std::to_string(::getpid()) + "_" + std::to_string(counter()++));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  static int& counter() {
    static int n = 0;
    return n;
  }
};

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// gunzip with zlib's own file reader (independent of the code under test).
std::string gunzip(const fs::path& p) {
  gzFile in = gzopen(p.c_str(), "rb");
  std::string text;
  char buffer[4096];
  int n;
  while ((n = gzread(in, buffer, sizeof buffer)) > 0) text.append(buffer, n);
  gzclose(in);
  return text;
}

TEST(Records, Names) {
  EXPECT_EQ(record_name("dat", 1, false), "dat-seed1");
  EXPECT_EQ(record_name("dat", 2, true), "dat-sample-seed2");
  EXPECT_EQ(record_name("", 3, false), "random-seed3");
  EXPECT_EQ(training_name("ablation-1", 2), "ablation-1-seed2");
}

TEST(Records, NormalisedCommandsReplacePathsAndDropWorkers) {
  const std::vector<std::pair<std::string, std::string>> roles = {
      {"/m/out/cache", "$CACHE"}, {"/m/out/runs/dat-seed1", "$RUN"}, {"/m/out", "$OUT"}};
  EXPECT_EQ(normalized_command({"eval", "--cache", "/m/out/cache", "--agent",
                                "dat:/m/out/runs/dat-seed1/best.pt", "--workers", "2", "--seed",
                                "1001", "--quiet", "--resume", "--out", "/m/out/x.jsonl"},
                               roles),
            "eval --cache $CACHE --agent dat:$RUN/best.pt --seed 1001 --out $OUT/x.jsonl");
  // A path only matches whole: /m/out/cache2 is not /m/out/cache, /m/outer not /m/out.
  EXPECT_EQ(normalized_command({"--cache", "/m/out/cache2", "--x", "/m/outer"}, roles),
            "--cache $OUT/cache2 --x /m/outer");
  EXPECT_EQ(
      normalized_command({"train", "--jobs", "8", "--val-workers", "3", "--seed", "1"}, roles),
      "train --seed 1");
  // Detectors in their canonical text.
  EXPECT_EQ(normalized_command({"--detector", "noisy"}, {}),
            "--detector " + parse_detector_spec("noisy")->text());
  EXPECT_NE(normalized_command({"--detector", "noisy"}, {}), "--detector noisy");
}

TEST(Records, DigestsSeeContentNotCompression) {
  TempDir t;
  write(t.path / "a.json", "{\"episodes\": [1, 2]}\n");
  gzFile out = gzopen((t.path / "a.json.gz").c_str(), "wb9");
  const std::string text = "{\"episodes\": [1, 2]}\n";
  gzwrite(out, text.data(), static_cast<unsigned>(text.size()));
  gzclose(out);
  write(t.path / "b.json", "{\"episodes\": [1, 3]}\n");
  auto a = content_digest((t.path / "a.json").string());
  auto agz = content_digest((t.path / "a.json.gz").string());
  auto b = content_digest((t.path / "b.json").string());
  ASSERT_TRUE(a && agz && b);
  EXPECT_EQ(*a, *agz);
  EXPECT_NE(*a, *b);
  EXPECT_EQ(a->rfind("fnv1a64:", 0), 0u);
  EXPECT_EQ(a->size(), 8u + 16u);
  // FNV-1a 64 of the empty string is its offset basis (the published constant).
  write(t.path / "empty", "");
  EXPECT_EQ(*content_digest((t.path / "empty").string()), "fnv1a64:cbf29ce484222325");
  EXPECT_FALSE(content_digest((t.path / "none").string()));
}

TEST(Records, LibraryDigestFollowsEveryRoom) {
  TempDir t;
  EXPECT_FALSE(library_digest(t.path.string()));  // no rooms
  write(t.path / "kitchen_01" / "scene.json", "{\"a\": 1}");
  write(t.path / "kitchen_02" / "scene.json", "{\"a\": 2}");
  write(t.path / "notes.txt", "not a room");
  auto d1 = library_digest(t.path.string());
  ASSERT_TRUE(d1);
  write(t.path / "kitchen_02" / "scene.json", "{\"a\": 3}");
  auto d2 = library_digest(t.path.string());
  ASSERT_TRUE(d2);
  EXPECT_NE(*d1, *d2);
  write(t.path / "kitchen_02" / "scene.json", "{\"a\": 2}");
  EXPECT_EQ(*library_digest(t.path.string()), *d1);
  // A renamed room is another library.
  fs::rename(t.path / "kitchen_02", t.path / "kitchen_03");
  EXPECT_NE(*library_digest(t.path.string()), *d1);
}

class PublishedRun : public ::testing::Test {
 protected:
  void SetUp() override {
    write(out.path / "results" / "dat-seed1.jsonl", lines);
    for (const auto& f : committed_training_files())
      write(out.path / "runs" / "dat-seed1" / f, "content of " + f + "\n");
    write(out.path / "runs" / "dat-seed1" / "best.pt", "weights are not committed");
    key = {{"format", "datnav-run-key/1"}, {"train", "train --seed 1"}, {"model_version", 1}};
  }
  TempDir out, folder;
  const std::string lines = "{\"episode\": 1}\n{\"episode\": 2}\n";
  nlohmann::json key;
};

TEST_F(PublishedRun, WritesRecordsKeyAndTrainingFiles) {
  EXPECT_EQ(find_committed_run(folder.path.string(), "dat-seed1", "dat-seed1", key).state,
            CommittedRun::State::Missing);
  auto written = publish_run(folder.path.string(), "dat-seed1", "dat-seed1",
                             (out.path / "results" / "dat-seed1.jsonl").string(),
                             (out.path / "runs" / "dat-seed1").string(), key);
  ASSERT_TRUE(written) << written.error().message;
  EXPECT_TRUE(*written);
  EXPECT_EQ(gunzip(folder.path / "dat-seed1.jsonl.gz"), lines);
  EXPECT_EQ(nlohmann::json::parse(read(folder.path / "dat-seed1.key.json")), key);
  for (const auto& f : committed_training_files())
    EXPECT_EQ(read(folder.path / "runs" / "dat-seed1" / f), "content of " + f + "\n");
  EXPECT_FALSE(fs::exists(folder.path / "runs" / "dat-seed1" / "best.pt"));
  // The same run again changes nothing; the gzip bytes are the same whenever made.
  const std::string packed = read(folder.path / "dat-seed1.jsonl.gz");
  written = publish_run(folder.path.string(), "dat-seed1", "dat-seed1",
                        (out.path / "results" / "dat-seed1.jsonl").string(),
                        (out.path / "runs" / "dat-seed1").string(), key);
  ASSERT_TRUE(written);
  EXPECT_FALSE(*written);
  const CommittedRun found =
      find_committed_run(folder.path.string(), "dat-seed1", "dat-seed1", key);
  EXPECT_EQ(found.state, CommittedRun::State::Match) << found.why;
  // Another configuration: found, but differs, naming the field; republishing replaces it.
  nlohmann::json other = key;
  other["train"] = "train --seed 1 --updates 9";
  const CommittedRun differs =
      find_committed_run(folder.path.string(), "dat-seed1", "dat-seed1", other);
  EXPECT_EQ(differs.state, CommittedRun::State::Differs);
  EXPECT_NE(differs.why.find("train"), std::string::npos) << differs.why;
  written = publish_run(folder.path.string(), "dat-seed1", "dat-seed1",
                        (out.path / "results" / "dat-seed1.jsonl").string(),
                        (out.path / "runs" / "dat-seed1").string(), other);
  ASSERT_TRUE(written);
  EXPECT_TRUE(*written);
  EXPECT_EQ(find_committed_run(folder.path.string(), "dat-seed1", "dat-seed1", other).state,
            CommittedRun::State::Match);
  EXPECT_EQ(read(folder.path / "dat-seed1.jsonl.gz"), packed);
}

// machine.txt is kept when a run has it (published and imported with the
// rest) and not asked of one that lacks it (runs committed before it existed).
TEST_F(PublishedRun, MachineFileTravelsWhenThereAndIsNotRequired) {
  ASSERT_EQ(optional_training_files(), std::vector<std::string>{"machine.txt"});
  TempDir bare;
  ASSERT_TRUE(publish_run(bare.path.string(), "dat-seed1", "dat-seed1",
                          (out.path / "results" / "dat-seed1.jsonl").string(),
                          (out.path / "runs" / "dat-seed1").string(), key));
  EXPECT_FALSE(fs::exists(bare.path / "runs" / "dat-seed1" / "machine.txt"));
  const CommittedRun old_run =
      find_committed_run(bare.path.string(), "dat-seed1", "dat-seed1", key);
  EXPECT_EQ(old_run.state, CommittedRun::State::Match) << old_run.why;
  TempDir old_copy;
  ASSERT_TRUE(import_run(old_run, (old_copy.path / "r.jsonl").string(),
                         (old_copy.path / "runs" / "dat-seed1").string()));
  EXPECT_FALSE(fs::exists(old_copy.path / "runs" / "dat-seed1" / "machine.txt"));

  const std::string machine = "from update 0: LibTorch 1.13.0, CPU; BLAS: OpenBLAS Haswell\n";
  write(out.path / "runs" / "dat-seed1" / "machine.txt", machine);
  ASSERT_TRUE(publish_run(folder.path.string(), "dat-seed1", "dat-seed1",
                          (out.path / "results" / "dat-seed1.jsonl").string(),
                          (out.path / "runs" / "dat-seed1").string(), key));
  EXPECT_EQ(read(folder.path / "runs" / "dat-seed1" / "machine.txt"), machine);
  const CommittedRun found =
      find_committed_run(folder.path.string(), "dat-seed1", "dat-seed1", key);
  ASSERT_EQ(found.state, CommittedRun::State::Match) << found.why;
  TempDir again;
  ASSERT_TRUE(import_run(found, (again.path / "r.jsonl").string(),
                         (again.path / "runs" / "dat-seed1").string()));
  EXPECT_EQ(read(again.path / "runs" / "dat-seed1" / "machine.txt"), machine);
}

// Records committed before keys existed (gzip made elsewhere): publishing
// adds the key and leaves their bytes as they are.
TEST_F(PublishedRun, OlderRecordsGetOnlyTheirKey) {
  fs::create_directories(folder.path);
  gzFile gz = gzopen((folder.path / "dat-seed1.jsonl.gz").c_str(), "wb1");
  gzwrite(gz, lines.data(), static_cast<unsigned>(lines.size()));
  gzclose(gz);
  const std::string before = read(folder.path / "dat-seed1.jsonl.gz");
  auto written = publish_run(folder.path.string(), "dat-seed1", "dat-seed1",
                             (out.path / "results" / "dat-seed1.jsonl").string(),
                             (out.path / "runs" / "dat-seed1").string(), key);
  ASSERT_TRUE(written) << written.error().message;
  EXPECT_TRUE(*written);
  EXPECT_EQ(read(folder.path / "dat-seed1.jsonl.gz"), before);
  EXPECT_EQ(find_committed_run(folder.path.string(), "dat-seed1", "dat-seed1", key).state,
            CommittedRun::State::Match);
}

TEST_F(PublishedRun, ImportGivesBackWhatWasPublished) {
  ASSERT_TRUE(publish_run(folder.path.string(), "dat-seed1", "dat-seed1",
                          (out.path / "results" / "dat-seed1.jsonl").string(),
                          (out.path / "runs" / "dat-seed1").string(), key));
  const CommittedRun found =
      find_committed_run(folder.path.string(), "dat-seed1", "dat-seed1", key);
  ASSERT_EQ(found.state, CommittedRun::State::Match);
  TempDir again;
  auto copied = import_run(found, (again.path / "dat-seed1.jsonl").string(),
                           (again.path / "runs" / "dat-seed1").string());
  ASSERT_TRUE(copied) << copied.error().message;
  EXPECT_EQ(read(again.path / "dat-seed1.jsonl"), lines);
  for (const auto& f : committed_training_files())
    EXPECT_EQ(read(again.path / "runs" / "dat-seed1" / f), "content of " + f + "\n");
}

TEST_F(PublishedRun, IncompleteOrBrokenFoldersAreNotTaken) {
  ASSERT_TRUE(publish_run(folder.path.string(), "dat-seed1", "dat-seed1",
                          (out.path / "results" / "dat-seed1.jsonl").string(),
                          (out.path / "runs" / "dat-seed1").string(), key));
  fs::remove(folder.path / "runs" / "dat-seed1" / "best.txt");
  CommittedRun c = find_committed_run(folder.path.string(), "dat-seed1", "dat-seed1", key);
  EXPECT_EQ(c.state, CommittedRun::State::Missing);
  EXPECT_NE(c.why.find("best.txt"), std::string::npos) << c.why;
  write(folder.path / "runs" / "dat-seed1" / "best.txt", "x");
  write(folder.path / "dat-seed1.key.json", "{not json");
  c = find_committed_run(folder.path.string(), "dat-seed1", "dat-seed1", key);
  EXPECT_EQ(c.state, CommittedRun::State::Differs);
  EXPECT_NE(c.why.find("not JSON"), std::string::npos) << c.why;
  fs::remove(folder.path / "dat-seed1.key.json");
  c = find_committed_run(folder.path.string(), "dat-seed1", "dat-seed1", key);
  EXPECT_EQ(c.state, CommittedRun::State::Missing);
  EXPECT_NE(c.why.find("unknown configuration"), std::string::npos) << c.why;
  // Publishing a run without its training files fails naming the file.
  fs::remove(out.path / "runs" / "dat-seed1" / "log.csv");
  auto failed = publish_run(folder.path.string(), "dat-seed1", "dat-seed1",
                            (out.path / "results" / "dat-seed1.jsonl").string(),
                            (out.path / "runs" / "dat-seed1").string(), key);
  ASSERT_FALSE(failed);
  EXPECT_NE(failed.error().message.find("log.csv"), std::string::npos);
  // Nor one with empty records.
  write(out.path / "results" / "empty.jsonl", "");
  failed = publish_run(folder.path.string(), "random-seed1", "",
                       (out.path / "results" / "empty.jsonl").string(), "", key);
  ASSERT_FALSE(failed);
  EXPECT_NE(failed.error().message.find("no records"), std::string::npos);
}

}  // namespace
}  // namespace datnav
