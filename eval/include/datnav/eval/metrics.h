// Metrics from result records alone (docs/design.md): SR, SPL, SNE for ALL and
// L* >= 5, episode length, the search / navigate phase split under both
// "first saw the target" definitions, and breakdowns; Markdown, LaTeX and CSV
// tables laid out like the paper's.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "datnav/base/expected.h"
#include "datnav/eval/runner.h"

namespace datnav {

struct MetricSet {
  int episodes = 0;
  double sr = 0;   // mean S_i
  double spl = 0;  // mean S_i L*_i / max(L_i, L*_i)
  // mean S_i L_i / (L^nav_i + 1), L^nav = actions after the target was first
  // seen: by the agent's detector (confidence > 0.4, the DAT code's rule and
  // the default of every table), and by ground-truth visibility. Never seen:
  // L^nav = L.
  double sne = 0;
  double sne_gt = 0;
  double mean_length = 0;  // mean L_i
};

struct PhaseSplit {
  double path_all = 0, path_search = 0, path_navigate = 0;  // mean actions per episode
  double sr_all = 0;
  double sr_seen = 0;  // success rate among episodes where the target was seen
  int seen_episodes = 0;
  double rotation_search = 0,
         rotation_navigate = 0;  // share of RotateLeft/Right among phase actions
  // Share of the successful episodes in which the detector lost the target
  // (no row above 0.4) at some step after its first sight; -1 when a record
  // does not say (written before datnav stored lost_step_detector). The
  // detector's sight whatever the split's definition.
  double lost_after_sight = -1;
  int successes = 0;
};

struct Metrics {
  MetricSet all, long_paths;  // ALL and L* >= 5
  PhaseSplit phase_gt, phase_detector;
  std::map<std::string, MetricSet> by_room_type, by_category;
};

MetricSet metric_set(const std::vector<const EpisodeRecord*>& records);
PhaseSplit phase_split(const std::vector<EpisodeRecord>& records, bool detector);
Metrics compute_metrics(const std::vector<EpisodeRecord>& records);

// Reads and merges result files (shards): identical duplicates are merged, a
// conflicting duplicate or a malformed line is an error naming file and line.
// Records of different runs (another run id, or for records without one
// another agent or seed) are refused unless `merge_runs`: shards of one run
// combine, a mix of runs is never scored as one by accident.
Expected<std::vector<EpisodeRecord>> read_results(const std::vector<std::string>& files,
                                                  bool merge_runs = false);

std::string metrics_json(const Metrics& m);
std::string metrics_text(const Metrics& m);

// A table row: a name and one result file per seed. `seeds`: how many seeds
// the row should have (0: as many as it has files); a row with fewer is
// partial, one with no files missing (make_table marks both).
struct TableRun {
  TableRun() = default;
  TableRun(std::string name_, std::vector<std::string> files_, int seeds_ = 0)
      : name(std::move(name_)), files(std::move(files_)), seeds(seeds_) {}
  std::string name;
  std::vector<std::string> files;
  int seeds = 0;
  // The memory table's own columns (a row's training runs, not its records):
  // bytes of memory an agent's navigation thinking reads (-1: unknown) and
  // each seed's training throughput in env steps per second (RL phase).
  std::int64_t memory_bytes = -1;
  std::vector<double> steps_per_second;
};
// Parses NAME=file[,file...]
Expected<TableRun> parse_table_run(const std::string& text);

// kind: sota | ablation | tamsa | structures | robothor | phase | sight | memory;
// memory: SR, SPL and SNE on L >= 5 paths, ALL SR, the memory an agent reads
// (KiB) and the training steps/s (TableRun's memory columns);
// format: md | latex | csv. sight: SR, SPL, SNE, the share of episodes whose
// target the detector saw, SR after that first sight and the share of
// successes that lost the target after it (PhaseSplit::lost_after_sight);
// every row after the first is followed by its difference from the first row,
// mean difference +- its standard error sqrt(sd1^2/n1 + sd2^2/n2) over seeds.
// `seen` picks the "first saw the target" definition of SNE and the phase
// split: "detector" (the default) or "gt"; the table's caption names it (md: a
// line under the table, LaTeX: a comment line, CSV: a "seen" column).
// A partial table (a row with fewer files than its `seeds`, or none) is made
// of what there is: a row with no files has its cells marked "—" (LaTeX
// "--", CSV empty), and the caption says how many seeds each partial row has.
// The sight table refuses a row without files.
Expected<std::string> make_table(const std::string& kind, const std::vector<TableRun>& runs,
                                 const std::string& format, const std::string& seen = "detector");

}  // namespace datnav
