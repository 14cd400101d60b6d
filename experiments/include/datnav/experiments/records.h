// Committed records of finished runs: what lets a table be finished over
// several sessions and machines without training a run twice.
//
// A records folder (results/<table>/ in the repository) holds, per row and seed:
//   NAME.jsonl.gz   the test records (NAME = record_name(): "dat-seed1",
//                   "dat-sample-seed1" for --sample, "random-seed2")
//   NAME.key.json   the configuration they came from (a run key, below)
//   runs/RUN/       the training's own record (RUN = training_name()): log.csv
//                   (the curve, val SR every val interval), best.txt (the chosen
//                   checkpoint's val SR and update), config.txt, train.txt
// and once: test.json.gz (the test episodes) and manifest.json (reproduce's).
//
// A run key is a JSON object: the library's digest, the val and test
// episodes' digests, the cache, train and test commands normalised (paths
// replaced by their roles, worker counts dropped, detectors canonical) and the
// model code version. Two runs with equal keys give the same records
// (datnav's runs are deterministic whatever the number of workers).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "datnav/base/expected.h"

namespace datnav {

// "VARIANT-seedS" ("random-seedS" for variant ""), "VARIANT-sample-seedS" when sampled.
std::string record_name(const std::string& variant, int seed, bool sample);
// "VARIANT-seedS": the training folder of a learned row's seed.
std::string training_name(const std::string& variant, int seed);

// A datnav command line (without the program) as a key compares it: each
// argument equal to or starting with a path of `roles` (path -> role, e.g.
// {"/tmp/out/cache", "$CACHE"}) has it replaced by the role (longest path
// first); --jobs, --workers, --val-workers and their values and --quiet
// and --resume are dropped (they change how fast, not what); a --detector
// value is replaced by its canonical text (datnav/render/detector.h). Joined by
// single spaces.
std::string normalized_command(const std::vector<std::string>& argv,
                               const std::vector<std::pair<std::string, std::string>>& roles);

// "fnv1a64:<16 hex digits>" of a file's content (gzip files decompressed).
Expected<std::string> content_digest(const std::string& file);
// The same over a scene library: every ROOM/scene.json in name order, each
// name and content hashed in. Fails naming the folder when it has none.
Expected<std::string> library_digest(const std::string& folder);

// What a records folder holds for one row and seed.
struct CommittedRun {
  enum class State { Match, Missing, Differs };
  State state = State::Missing;
  std::string why;       // Missing or Differs: what is missing, or the first key field that differs
  std::string records;   // FOLDER/NAME.jsonl.gz
  std::string training;  // FOLDER/runs/RUN ("" for the random agent)
};
// Looks NAME up in `folder` and compares its key with `key`. `training` is
// training_name() of a learned row, "" for the random agent (then no runs/ folder).
CommittedRun find_committed_run(const std::string& folder, const std::string& name,
                                const std::string& training, const nlohmann::json& key);

// The training files a records folder keeps of each run.
const std::vector<std::string>& committed_training_files();
// Those it keeps when a run has them, and does not ask of a committed run:
// machine.txt (the LibTorch and BLAS kernels of each training session; runs
// committed before it existed lack it).
const std::vector<std::string>& optional_training_files();

// Writes one finished run into `folder`: the records file `records` (plain or
// gzip JSON lines) gzip-compressed as NAME.jsonl.gz, NAME.key.json, and the
// training files of `training_dir` ("" for the random agent) under
// runs/RUN/. Every file is written whole (temporary file, then rename). A
// folder already holding NAME with the same key and the same records is left
// as it is (returns false); with another key it is replaced (returns true).
// Fails naming the file when a write fails or a training file is missing.
Expected<bool> publish_run(const std::string& folder, const std::string& name,
                           const std::string& training, const std::string& records,
                           const std::string& training_dir, const nlohmann::json& key);

// Copies a committed run (a Match of find_committed_run) into a reproduction
// folder: its records to `records_to` (plain JSON lines) and its training
// files into `training_to` (created). Fails naming the file.
Expected<bool> import_run(const CommittedRun& run, const std::string& records_to,
                          const std::string& training_to);

}  // namespace datnav
