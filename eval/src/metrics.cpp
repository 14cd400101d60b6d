#include "datnav/eval/metrics.h"

#include "datnav/eval/episodes.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <tuple>

#include "datnav/base/file_io.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

bool is_rotation(const std::string& a) { return a == "RotateLeft" || a == "RotateRight"; }

json set_json(const MetricSet& s) {
  return {{"episodes", s.episodes}, {"SR", s.sr},         {"SPL", s.spl},
          {"SNE", s.sne},           {"SNE_gt", s.sne_gt}, {"mean_length", s.mean_length}};
}
json phase_json(const PhaseSplit& p) {
  return {{"path_length_all", p.path_all},
          {"path_length_search", p.path_search},
          {"path_length_navigate", p.path_navigate},
          {"success_rate_all", p.sr_all},
          {"success_rate_seen", p.sr_seen},
          {"seen_episodes", p.seen_episodes},
          {"lost_after_sight", p.lost_after_sight},
          {"rotation_rate_search", p.rotation_search},
          {"rotation_rate_navigate", p.rotation_navigate}};
}

}  // namespace

MetricSet metric_set(const std::vector<const EpisodeRecord*>& unordered) {
  MetricSet m;
  m.episodes = static_cast<int>(unordered.size());
  if (unordered.empty()) return m;
  // Floating-point sums depend on their order: summed in an order fixed by
  // the fields each term depends on, the result (and `metrics --json`) is the
  // same whatever the order of the records. Records that tie add equal terms.
  std::vector<const EpisodeRecord*> records = unordered;
  std::sort(records.begin(), records.end(), [](const EpisodeRecord* a, const EpisodeRecord* b) {
    return std::tie(a->success, a->optimal, a->length, a->seen_step_detector, a->seen_step_gt) <
           std::tie(b->success, b->optimal, b->length, b->seen_step_detector, b->seen_step_gt);
  });
  for (const EpisodeRecord* r : records) {
    const double s = r->success ? 1.0 : 0.0;
    m.sr += s;
    m.spl += s * r->optimal / std::max(r->length, r->optimal);
    const int nav = r->seen_step_detector >= 0 ? r->length - r->seen_step_detector : r->length;
    const int nav_gt = r->seen_step_gt >= 0 ? r->length - r->seen_step_gt : r->length;
    m.sne += s * r->length / (nav + 1.0);
    m.sne_gt += s * r->length / (nav_gt + 1.0);
    m.mean_length += r->length;
  }
  const double n = static_cast<double>(records.size());
  m.sr /= n;
  m.spl /= n;
  m.sne /= n;
  m.sne_gt /= n;
  m.mean_length /= n;
  return m;
}

PhaseSplit phase_split(const std::vector<EpisodeRecord>& records, bool detector) {
  PhaseSplit p;
  if (records.empty()) return p;
  long search_actions = 0, search_rotations = 0, nav_actions = 0, nav_rotations = 0;
  int seen_successes = 0, lost_successes = 0;
  bool lost_known = true;
  for (const auto& r : records) {
    if (r.lost_step_detector < -1) lost_known = false;
    if (r.success) {
      ++p.successes;
      lost_successes += r.lost_step_detector >= 0;
    }
    const int seen = detector ? r.seen_step_detector : r.seen_step_gt;
    const int split = seen >= 0 ? std::min(seen, r.length) : r.length;
    p.path_all += r.length;
    p.path_search += split;
    p.path_navigate += r.length - split;
    p.sr_all += r.success;
    if (seen >= 0) {
      ++p.seen_episodes;
      seen_successes += r.success;
    }
    for (int i = 0; i < static_cast<int>(r.actions.size()); ++i) {
      const bool rotation = is_rotation(r.actions[i]);
      if (i < split) {
        ++search_actions;
        search_rotations += rotation;
      } else {
        ++nav_actions;
        nav_rotations += rotation;
      }
    }
  }
  const double n = static_cast<double>(records.size());
  p.path_all /= n;
  p.path_search /= n;
  p.path_navigate /= n;
  p.sr_all /= n;
  p.sr_seen = p.seen_episodes ? double(seen_successes) / p.seen_episodes : 0.0;
  if (lost_known) p.lost_after_sight = p.successes ? double(lost_successes) / p.successes : 0.0;
  p.rotation_search = search_actions ? double(search_rotations) / search_actions : 0.0;
  p.rotation_navigate = nav_actions ? double(nav_rotations) / nav_actions : 0.0;
  return p;
}

Metrics compute_metrics(const std::vector<EpisodeRecord>& records) {
  Metrics m;
  std::vector<const EpisodeRecord*> all, long_paths;
  std::map<std::string, std::vector<const EpisodeRecord*>> by_type, by_category;
  for (const auto& r : records) {
    all.push_back(&r);
    if (r.optimal >= 5) long_paths.push_back(&r);
    by_type[r.room_type].push_back(&r);
    by_category[r.object_category].push_back(&r);
  }
  m.all = metric_set(all);
  m.long_paths = metric_set(long_paths);
  m.phase_gt = phase_split(records, false);
  m.phase_detector = phase_split(records, true);
  for (const auto& [k, v] : by_type) m.by_room_type[k] = metric_set(v);
  for (const auto& [k, v] : by_category) m.by_category[k] = metric_set(v);
  return m;
}

Expected<std::vector<EpisodeRecord>> read_results(const std::vector<std::string>& files,
                                                  bool merge_runs) {
  std::vector<EpisodeRecord> out;
  std::map<std::string, std::pair<std::string, std::string>> seen;  // id -> (line, where)
  // The first record's run (id, agent + seed) and where it is, to compare the others with.
  std::optional<std::pair<EpisodeRecord, std::string>> first_run;
  auto run_text = [](const EpisodeRecord& r) {
    return "agent " + r.agent + ", seed " + std::to_string(r.seed) +
           (r.run.empty() ? "" : ", run " + r.run);
  };
  for (const auto& file : files) {
    std::error_code ec;
    if (fs::is_directory(file, ec)) return make_error(file, "is a folder, not a result file");
    // Gzip files (committed records under results/: *.jsonl.gz) are read whole.
    std::ifstream plain;
    std::istringstream unpacked;
    std::istream* source = &plain;
    if (file.size() > 3 && file.compare(file.size() - 3, 3, ".gz") == 0) {
      auto text = read_maybe_gzip(file);
      if (!text) return text.error();
      unpacked.str(std::move(text).value());
      source = &unpacked;
    } else {
      plain.open(file, std::ios::binary);
      if (!plain) {
        const int err = errno;
        return make_error(
            file, err == ENOENT ? "no such result file" : "cannot be read: " + describe_errno(err));
      }
    }
    std::istream& in = *source;
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      if (line.empty()) continue;
      const std::string where = file + ":" + std::to_string(number);
      auto record = record_from_json_line(line, where);
      if (!record) return record.error();
      if (!first_run) {
        first_run.emplace(*record, where);
      } else if (!merge_runs) {
        const EpisodeRecord& a = first_run->first;
        const bool same_run = a.agent == record->agent && a.seed == record->seed &&
                              (a.run.empty() || record->run.empty() || a.run == record->run);
        if (!same_run)
          return make_error(where, "belongs to another run (" + run_text(*record) + ") than " +
                                       first_run->second + " (" + run_text(a) +
                                       "); pass --merge-runs to score different runs together");
      }
      const auto it = seen.find(record->episode_id);
      if (it != seen.end()) {
        if (it->second.first != line) {
          return make_error(where, "episode \"" + record->episode_id +
                                       "\" differs from the one in " + it->second.second);
        }
        continue;
      }
      seen[record->episode_id] = {line, where};
      out.push_back(std::move(record).value());
    }
    if (in.bad()) return make_error(file, "read failed: " + describe_errno(errno));
  }
  if (out.empty()) return make_error(files.empty() ? "metrics" : files.front(), "holds no results");
  return out;
}

std::string metrics_json(const Metrics& m) {
  json j = {{"all", set_json(m.all)},
            {"L>=5", set_json(m.long_paths)},
            {"phase_ground_truth", phase_json(m.phase_gt)},
            {"phase_detector", phase_json(m.phase_detector)}};
  for (const auto& [k, v] : m.by_room_type) j["by_room_type"][k] = set_json(v);
  for (const auto& [k, v] : m.by_category) j["by_category"][k] = set_json(v);
  return j.dump(2);
}

std::string metrics_text(const Metrics& m) {
  std::ostringstream o;
  char line[256];
  auto row = [&](const std::string& name, const MetricSet& s) {
    std::snprintf(line, sizeof line, "  %-16s %6d  %6.2f  %6.2f  %7.2f  %7.2f  %6.1f\n",
                  name.c_str(), s.episodes, 100 * s.sr, 100 * s.spl, 100 * s.sne, 100 * s.sne_gt,
                  s.mean_length);
    o << line;
  };
  o << "SNE: navigate phase from the detector's first sight (confidence > 0.4); "
       "SNEgt: from ground-truth visibility\n";
  o << "                   episodes   SR %   SPL %   SNE %  SNEgt %  length\n";
  row("ALL", m.all);
  row("L>=5", m.long_paths);
  o << "\nby room type\n";
  for (const auto& [k, v] : m.by_room_type) row(k, v);
  o << "\nby category\n";
  for (const auto& [k, v] : m.by_category) row(k, v);
  auto phase = [&](const char* name, const PhaseSplit& p) {
    std::snprintf(line, sizeof line,
                  "  %-13s path %.2f = search %.2f + navigate %.2f | SR %.2f%%, after seen %.2f%% "
                  "(%d seen) | "
                  "rotations search %.2f%%, navigate %.2f%%\n",
                  name, p.path_all, p.path_search, p.path_navigate, 100 * p.sr_all, 100 * p.sr_seen,
                  p.seen_episodes, 100 * p.rotation_search, 100 * p.rotation_navigate);
    o << line;
  };
  o << "\nphase split (first saw the target by ...)\n";
  phase("ground truth", m.phase_gt);
  phase("detector", m.phase_detector);
  return o.str();
}

Expected<TableRun> parse_table_run(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) {
    return make_error("--run \"" + text + "\"",
                      "expected NAME=results.jsonl[,more.jsonl...] (one file per seed)");
  }
  TableRun run;
  run.name = text.substr(0, eq);
  std::stringstream files(text.substr(eq + 1));
  std::string f;
  while (std::getline(files, f, ',')) {
    if (!f.empty()) run.files.push_back(f);
  }
  return run;
}

namespace {

struct Stat {
  double mean = 0, sd = 0;
};
Stat stat(const std::vector<double>& v) {
  Stat s;
  for (double x : v) s.mean += x;
  s.mean /= v.size();
  if (v.size() > 1) {
    for (double x : v) s.sd += (x - s.mean) * (x - s.mean);
    s.sd = std::sqrt(s.sd / (v.size() - 1));  // sample standard deviation over seeds
  }
  return s;
}

std::string cell(const Stat& s, const std::string& format, bool percent_sign, int seeds) {
  char buffer[96];
  const char* pct = percent_sign ? (format == "latex" ? "\\%" : "%") : "";
  if (seeds < 2) {
    std::snprintf(buffer, sizeof buffer, "%.2f%s", s.mean, pct);
  } else if (format == "latex") {
    std::snprintf(buffer, sizeof buffer, "$%.2f%s_{\\pm%.2f%s}$", s.mean, pct, s.sd, pct);
  } else {
    std::snprintf(buffer, sizeof buffer, "%.2f%s ± %.2f%s", s.mean, pct, s.sd, pct);
  }
  return buffer;
}

// Mean difference b - a of two seed sets and its standard error.
Stat difference(const std::vector<double>& a, const std::vector<double>& b) {
  const Stat sa = stat(a), sb = stat(b);
  Stat d;
  d.mean = sb.mean - sa.mean;
  d.sd = std::sqrt(sa.sd * sa.sd / a.size() + sb.sd * sb.sd / b.size());
  return d;
}

std::string signed_cell(const Stat& s, const std::string& format, bool with_error) {
  char buffer[96];
  if (!with_error)
    std::snprintf(buffer, sizeof buffer, "%+.2f", s.mean);
  else if (format == "latex")
    std::snprintf(buffer, sizeof buffer, "$%+.2f_{\\pm%.2f}$", s.mean, s.sd);
  else
    std::snprintf(buffer, sizeof buffer, "%+.2f ± %.2f", s.mean, s.sd);
  return buffer;
}

// The CSV of a table: "NAME mean,NAME sd" per figure column, `extra` (with its
// value per row) appended when not empty.
void write_csv(std::ostringstream& o, const std::vector<std::string>& header,
               const std::vector<std::vector<std::string>>& rows, const std::string& extra_name,
               const std::string& extra_value) {
  o << header[0];
  for (std::size_t c = 1; c < header.size(); ++c)
    o << "," << header[c] << " mean," << header[c] << " sd";
  o << (extra_name.empty() ? "" : "," + extra_name) << "\n";
  for (const auto& row : rows) {
    for (std::size_t c = 0; c < row.size(); ++c) o << (c ? "," : "") << row[c];
    o << (extra_name.empty() ? "" : "," + extra_value) << "\n";
  }
}

// A Markdown table: the header (a " (%)" after the columns `percent` picks),
// the rule and the rows.
template <typename Percent>
void write_md(std::ostringstream& o, const std::vector<std::string>& header,
              const std::vector<std::vector<std::string>>& rows, Percent percent) {
  o << "|";
  for (const auto& h : header) o << " " << h << (percent(h) ? " (%)" : "") << " |";
  o << "\n|";
  for (std::size_t c = 0; c < header.size(); ++c) o << "---|";
  o << "\n";
  for (const auto& row : rows) {
    o << "|";
    for (const auto& c : row) o << " " << c << " |";
    o << "\n";
  }
}

// The perception diagnostic (make_table's "sight" kind).
Expected<std::string> sight_table(const std::vector<TableRun>& runs, const std::string& format) {
  const std::vector<std::string> header = {
      "Method", "SR", "SPL", "SNE", "Seen", "SR after sight", "Lost after sight"};
  // columns[run][column] = one value per seed; -1 marks "not recorded".
  std::vector<std::vector<std::vector<double>>> columns;
  std::vector<bool> lost_known;
  for (const auto& run : runs) {
    std::vector<std::vector<double>> c(header.size() - 1);
    bool known = true;
    for (const auto& file : run.files) {
      auto records = read_results({file});
      if (!records) return records.error();
      const Metrics m = compute_metrics(*records);
      const PhaseSplit& p = m.phase_detector;
      known = known && p.lost_after_sight >= 0;
      const double v[] = {
          100 * m.all.sr,  100 * m.all.spl,
          100 * m.all.sne, m.all.episodes ? 100.0 * p.seen_episodes / m.all.episodes : 0.0,
          100 * p.sr_seen, 100 * p.lost_after_sight};
      for (std::size_t k = 0; k < c.size(); ++k) c[k].push_back(v[k]);
    }
    columns.push_back(std::move(c));
    lost_known.push_back(known);
  }
  const std::size_t lost_column = header.size() - 2;
  auto mean_cell = [&](const std::vector<double>& v, int seeds) -> std::string {
    const Stat s = stat(v);
    if (format == "csv") {
      char buffer[64];
      std::snprintf(buffer, sizeof buffer, "%.4f,%.4f", s.mean, s.sd);
      return buffer;
    }
    return cell(s, format, false, seeds);
  };
  std::vector<std::vector<std::string>> rows;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const int seeds = static_cast<int>(runs[r].files.size());
    std::vector<std::string> row = {runs[r].name};
    for (std::size_t k = 0; k < columns[r].size(); ++k)
      row.push_back(k == lost_column && !lost_known[r] ? (format == "csv" ? "," : "n/a")
                                                       : mean_cell(columns[r][k], seeds));
    rows.push_back(std::move(row));
    if (r == 0) continue;
    const bool errors = runs[0].files.size() > 1 && runs[r].files.size() > 1;
    std::vector<std::string> diff = {runs[r].name + " − " + runs[0].name};
    for (std::size_t k = 0; k < columns[r].size(); ++k) {
      if (k == lost_column && !(lost_known[0] && lost_known[r])) {
        diff.push_back(format == "csv" ? "," : "n/a");
        continue;
      }
      const Stat d = difference(columns[0][k], columns[r][k]);
      if (format == "csv") {
        char buffer[64];
        std::snprintf(buffer, sizeof buffer, "%.4f,%.4f", d.mean, d.sd);
        diff.push_back(buffer);
      } else {
        diff.push_back(signed_cell(d, format, errors));
      }
    }
    rows.push_back(std::move(diff));
  }
  const std::string caption =
      "All figures in percent. Seen: episodes in which the agent's detector saw the target "
      "(confidence > 0.4); SR after sight: the success rate of those episodes; Lost after "
      "sight: the share of successful episodes in which the detector stopped seeing the "
      "target at some step after its first sight (n/a: records written before datnav "
      "stored it); SNE by the detector's sight. Rows: mean ± sd over the seeds of each row; "
      "a difference row: the difference of the means ± its standard error";
  std::ostringstream o;
  if (format == "csv") {
    write_csv(o, header, rows, "", "");
  } else if (format == "md") {
    write_md(o, header, rows, [&](const std::string& h) { return h != header[0]; });
    o << "\n" << caption << ".\n";
  } else {
    std::string ascii = caption;
    for (const std::string& from : {std::string("±"), std::string("−")})
      for (auto at = ascii.find(from); at != std::string::npos; at = ascii.find(from))
        ascii.replace(at, from.size(), from == "±" ? "+-" : "-");
    o << "% " << ascii << ".\n\\begin{tabular}{c|ccc|ccc}\n\\hline\n";
    o << "Method & SR & SPL & SNE & Seen & SR after sight & Lost after sight \\\\ \\hline "
         "\\hline\n";
    for (const auto& row : rows) {
      for (std::size_t c = 0; c < row.size(); ++c) {
        std::string text = row[c];
        if (const auto at = text.find("−"); at != std::string::npos) text.replace(at, 3, "$-$");
        o << (c ? " & " : "") << text;
      }
      o << " \\\\\n";
    }
    o << "\\hline\n\\end{tabular}\n";
  }
  return o.str();
}

// What make_table() draws for a kind: its flags and header.
struct TableShape {
  bool detector = true;  // --seen detector (else ground truth)
  bool phase = false, memory = false;
  bool with_length = false;  // the structures and RoboTHOR tables' mean episode length
  std::vector<std::string> header;
};

TableShape table_shape(const std::string& kind, bool detector) {
  TableShape t;
  t.detector = detector;
  t.phase = kind == "phase";
  t.memory = kind == "memory";
  // The paper's structures and RoboTHOR tables end with the mean episode length (actions).
  t.with_length = kind == "structures" || kind == "robothor";
  if (t.phase) {
    t.header = {"Method", "Path ALL",       "Path Search",     "Path Navigate",
                "SR ALL", "SR Seen Target", "Rotation Search", "Rotation Navigate"};
  } else if (t.memory) {
    t.header = {"Memory", "L>=5 SR",   "L>=5 SPL",     "L>=5 SNE",
                "ALL SR", "KiB/agent", "Train steps/s"};
  } else {
    t.header = {kind == "sota" || kind == "robothor" ? "Method" : "Model",
                "ALL SR",
                "ALL SPL",
                "ALL SNE",
                "L>=5 SR",
                "L>=5 SPL",
                "L>=5 SNE"};
    if (t.with_length) t.header.push_back("Episode Length");
  }
  return t;
}

// Per column, the figure of each of the run's result files (seeds).
Expected<std::vector<std::vector<double>>> run_columns(const TableRun& run, const TableShape& t) {
  const bool detector = t.detector;
  std::vector<std::vector<double>> columns(t.header.size() - 1);
  for (const auto& file : run.files) {
    auto records = read_results({file});
    if (!records) return records.error();
    const Metrics m = compute_metrics(*records);
    std::vector<double> v;
    if (t.memory) {
      v = {100 * m.long_paths.sr, 100 * m.long_paths.spl,
           100 * (detector ? m.long_paths.sne : m.long_paths.sne_gt), 100 * m.all.sr};
    } else if (t.phase) {
      const PhaseSplit& p = detector ? m.phase_detector : m.phase_gt;
      v = {p.path_all,      p.path_search,           p.path_navigate,          100 * p.sr_all,
           100 * p.sr_seen, 100 * p.rotation_search, 100 * p.rotation_navigate};
    } else {
      v = {100 * m.all.sr,
           100 * m.all.spl,
           100 * (detector ? m.all.sne : m.all.sne_gt),
           100 * m.long_paths.sr,
           100 * m.long_paths.spl,
           100 * (detector ? m.long_paths.sne : m.long_paths.sne_gt)};
      if (t.with_length) v.push_back(m.all.mean_length);
    }
    for (std::size_t c = 0; c < v.size(); ++c) columns[c].push_back(v[c]);
  }
  if (t.memory) {
    // The run's own columns: one memory figure, the seeds' throughputs.
    columns[4] = {run.memory_bytes >= 0 ? static_cast<double>(run.memory_bytes) / 1024.0 : NAN};
    columns[5] = run.steps_per_second;
  }
  return columns;
}

// A row's cells: the name, then each column's mean (± sd) as the format writes it.
std::vector<std::string> table_row(const TableRun& run,
                                   const std::vector<std::vector<double>>& columns,
                                   const TableShape& t, const std::string& format) {
  std::vector<std::string> row = {run.name};
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const bool pct = t.phase && c >= 3;
    if (t.memory && c >= 4) {
      const Stat s = stat(columns[c]);
      char buffer[64];
      if (columns[c].empty() || std::isnan(s.mean))
        std::snprintf(buffer, sizeof buffer, "%s", format == "csv" ? "," : "n/a");
      else if (format == "csv")
        std::snprintf(buffer, sizeof buffer, "%.4f,%.4f", s.mean, s.sd);
      else if (c == 4)
        std::snprintf(buffer, sizeof buffer, "%.2f", s.mean);
      else
        std::snprintf(buffer, sizeof buffer, "%.0f", s.mean);
      row.push_back(buffer);
      continue;
    }
    if (format == "csv") {
      const Stat s = stat(columns[c]);
      char buffer[64];
      std::snprintf(buffer, sizeof buffer, "%.4f,%.4f", s.mean, s.sd);
      row.push_back(buffer);
    } else {
      row.push_back(cell(stat(columns[c]), format, pct, static_cast<int>(run.files.size())));
    }
  }
  return row;
}

// What the cells are: a single run's figures, or mean and sd over seeds, and
// for a partial table how many seeds each short row has.
Expected<std::string> table_spread(const std::vector<TableRun>& runs) {
  std::size_t fewest = 0, most = 0;
  bool any = false;
  std::string partial;  // "NAME k of N seeds" for each row short of its seeds
  for (const auto& run : runs) {
    if (run.seeds > 0 && static_cast<int>(run.files.size()) < run.seeds) {
      partial += std::string(partial.empty() ? "" : ", ") + run.name + " " +
                 std::to_string(run.files.size()) + " of " + std::to_string(run.seeds);
    }
    if (run.files.empty()) continue;
    fewest = any ? std::min(fewest, run.files.size()) : run.files.size();
    most = std::max(most, run.files.size());
    any = true;
  }
  if (!any) return make_error("--run", "no row has a results file");
  std::string spread;
  if (most <= 1)
    spread = "one run per row (no spread over seeds)";
  else if (fewest == most)
    spread = "mean ± sd over " + std::to_string(most) + " seeds per row";
  else
    spread = "mean ± sd over the seeds of each row (" + std::to_string(fewest) + " to " +
             std::to_string(most) + "; a row of one run has no sd)";
  if (!partial.empty()) spread += "; partial table, seeds so far: " + partial + " (— none yet)";
  return spread;
}

// The LaTeX tabular of every kind but sight.
void write_latex_table(std::ostream& o, const TableShape& t,
                       const std::vector<std::vector<std::string>>& rows,
                       const std::string& caption, const std::string& spread) {
  const bool phase = t.phase, with_length = t.with_length;
  if (t.memory) {
    o << "% " << caption << "; " << spread << ".\n\\begin{tabular}{c|cccc|cc}\n\\hline\n";
    o << "Memory & $\\mathbb{L}\\ge 5$ SR & $\\mathbb{L}\\ge 5$ SPL & $\\mathbb{L}\\ge 5$ SNE & "
         "ALL SR & KiB/agent & Train steps/s \\\\ \\hline \\hline\n";
    for (const auto& row : rows) {
      for (std::size_t c = 0; c < row.size(); ++c) o << (c ? " & " : "") << row[c];
      o << " \\\\\n";
    }
    o << "\\hline\n\\end{tabular}\n";
    return;
  }
  const std::size_t n = t.header.size();
  std::string ascii = spread;
  if (const auto at = ascii.find("±"); at != std::string::npos) ascii.replace(at, 2, "+-");
  if (const auto at = ascii.find("—"); at != std::string::npos) ascii.replace(at, 3, "--");
  o << "% " << caption << "; " << ascii << ".\n";
  o << "\\begin{tabular}{c|"
    << (phase         ? "ccc|cc|cc"
        : with_length ? "ccc|ccc|c"
                      : "ccc|ccc")
    << "}\n\\hline\n";
  if (phase) {
    o << "\\multirow{2}{*}{Method} & \\multicolumn{3}{c|}{Path Length} & "
         "\\multicolumn{2}{c|}{Success Rate} & "
         "\\multicolumn{2}{c}{Rotation Action Rate} \\\\\n & ALL & Search & Navigate & ALL & "
         "Seen Target & Search & "
         "Navigate \\\\ \\hline \\hline\n";
  } else {
    o << "\\multirow{2}{*}{" << t.header[0]
      << "} & \\multicolumn{3}{c|}{ALL (\\%)} & \\multicolumn{3}{c" << (with_length ? "|" : "")
      << "}{$\\mathbb{L}\\ge 5$ (\\%)}"
      << (with_length ? " & \\multirow{2}{*}{Episode Length}" : "")
      << " \\\\\n & SR & SPL & SNE & SR & SPL & SNE" << (with_length ? " &" : "")
      << " \\\\ \\hline \\hline\n";
  }
  for (const auto& row : rows) {
    for (std::size_t c = 0; c < n; ++c) o << (c ? " & " : "") << row[c];
    o << " \\\\\n";
  }
  o << "\\hline\n\\end{tabular}\n";
}

}  // namespace

Expected<std::string> make_table(const std::string& kind, const std::vector<TableRun>& runs,
                                 const std::string& format, const std::string& seen) {
  if (seen != "detector" && seen != "gt") return make_error("--seen", "must be detector or gt");
  const bool detector = seen == "detector";
  const std::string caption =
      detector ? "SNE and the phase split: the navigate phase starts when the agent's detector "
                 "first sees the target (confidence > 0.4)"
               : "SNE and the phase split: the navigate phase starts when the target is first "
                 "visible (ground truth)";
  if (format != "md" && format != "latex" && format != "csv")
    return make_error("--format", "must be md, latex or csv");
  if (kind == "sight") {
    if (!detector)
      return make_error("--seen", "the sight table measures the detector's sight; drop --seen gt");
    if (runs.empty()) return make_error("--run", "give at least one NAME=results.jsonl");
    for (const auto& run : runs)
      if (run.files.empty()) return make_error("--run " + run.name, "no results file");
    return sight_table(runs, format);
  }
  if (kind != "phase" && kind != "memory" && kind != "sota" && kind != "ablation" &&
      kind != "tamsa" && kind != "structures" && kind != "robothor") {
    return make_error(
        "--kind", "must be sota, ablation, tamsa, structures, robothor, phase, sight or memory");
  }
  const TableShape t = table_shape(kind, detector);
  if (runs.empty()) return make_error("--run", "give at least one NAME=results.jsonl");
  std::vector<std::vector<std::string>> rows;
  for (const auto& run : runs) {
    if (run.files.empty()) {  // a missing row of a partial table
      const std::string mark = format == "md" ? "—" : format == "latex" ? "--" : ",";
      std::vector<std::string> row = {run.name};
      row.insert(row.end(), t.header.size() - 1, mark);
      rows.push_back(row);
      continue;
    }
    auto columns = run_columns(run, t);
    if (!columns) return columns.error();
    rows.push_back(table_row(run, *columns, t, format));
  }
  auto spread = table_spread(runs);
  if (!spread) return spread.error();
  std::ostringstream o;
  if (format == "csv") {
    write_csv(o, t.header, rows, "seen", detector ? "detector>0.4" : "ground-truth");
  } else if (format == "md") {
    write_md(o, t.header, rows, [&](const std::string& h) {
      return !t.phase && h != t.header[0] && h != "Episode Length" && h != "KiB/agent" &&
             h != "Train steps/s";
    });
    o << "\n" << caption << "; " << *spread << ".\n";
    if (t.memory)
      o << "\nKiB/agent: the memory an agent's navigation thinking reads (L nodes: the TOMG's "
           "9 floats each, or the pose and the stored object or image features); Train steps/s: "
           "the training's env steps per second in its RL phase (mean over the seeds, as the "
           "runs were run: compare rows of one reproduction).\n";
  } else {
    write_latex_table(o, t, rows, caption, *spread);
  }
  return o.str();
}

}  // namespace datnav
