#include "datnav/experiments/records.h"

#include <zlib.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "datnav/base/file_io.h"
#include "datnav/base/hash.h"
#include "datnav/eval/episodes.h"
#include "datnav/render/detector.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;

std::string digest_text(std::uint64_t h) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "fnv1a64:%016llx", static_cast<unsigned long long>(h));
  return buffer;
}

// gzip of `text` with no name and no time in its header: the same bytes
// whenever and wherever it is made.
Expected<std::string> gzip_bytes(const std::string& text, const std::string& file) {
  z_stream z{};
  if (deflateInit2(&z, 9, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    return make_error(file, "cannot start gzip compression");
  std::string out(deflateBound(&z, static_cast<uLong>(text.size())) + 64, '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(text.data()));
  z.avail_in = static_cast<uInt>(text.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  const int status = deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  if (status != Z_STREAM_END) return make_error(file, "gzip compression failed");
  return out;
}

Expected<std::string> read_text(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return make_error(file, "cannot be read");
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) return make_error(file, "cannot be read");
  return s.str();
}

// The first key (in the order of `want`) whose value differs, with both values.
std::string first_difference(const nlohmann::json& want, const nlohmann::json& have) {
  if (!have.is_object()) return "not a run key";
  for (const auto& [k, v] : want.items()) {
    if (!have.contains(k)) return k + " missing";
    if (have[k] != v) return k + ": committed " + have[k].dump() + ", here " + v.dump();
  }
  for (const auto& [k, v] : have.items()) {
    if (!want.contains(k)) return k + ": committed " + v.dump() + ", here none";
  }
  return "";
}

}  // namespace

std::string record_name(const std::string& variant, int seed, bool sample) {
  return (variant.empty() ? std::string("random") : variant) + (sample ? "-sample" : "") + "-seed" +
         std::to_string(seed);
}

std::string training_name(const std::string& variant, int seed) {
  return variant + "-seed" + std::to_string(seed);
}

std::string normalized_command(const std::vector<std::string>& argv,
                               const std::vector<std::pair<std::string, std::string>>& roles) {
  auto sorted = roles;
  std::sort(sorted.begin(), sorted.end(),
            [](const auto& a, const auto& b) { return a.first.size() > b.first.size(); });
  std::string line;
  for (std::size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (a == "--jobs" || a == "--workers" || a == "--val-workers") {
      ++i;  // and its value
      continue;
    }
    if (a == "--quiet" || a == "--resume") continue;
    std::string v = a;
    if (i > 0 && argv[i - 1] == "--detector") {
      if (auto spec = parse_detector_spec(a)) v = spec->text();
    } else {
      for (const auto& [path, role] : sorted) {
        if (path.empty()) continue;
        // A path argument, or an agent spec "KIND:PATH..." that holds one.
        const auto at = v.find(path);
        if (at == std::string::npos) continue;
        const bool starts = at == 0 || v[at - 1] == ':';
        const std::size_t end = at + path.size();
        const bool ends = end == v.size() || v[end] == '/';
        if (starts && ends) {
          v.replace(at, path.size(), role);
          break;
        }
      }
    }
    line += (line.empty() ? "" : " ") + v;
  }
  return line;
}

Expected<std::string> content_digest(const std::string& file) {
  auto text = read_maybe_gzip(file);
  if (!text) return text.error();
  return digest_text(fnv1a64(*text));
}

Expected<std::string> library_digest(const std::string& folder) {
  std::error_code ec;
  std::vector<std::string> rooms;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (fs::is_regular_file(entry.path() / "scene.json"))
      rooms.push_back(entry.path().filename().string());
  }
  if (ec) return make_error(folder, "cannot be read: " + ec.message());
  if (rooms.empty()) return make_error(folder, "holds no ROOM/scene.json");
  std::sort(rooms.begin(), rooms.end());
  std::uint64_t h = fnv1a64("datnav-library");
  for (const auto& room : rooms) {
    auto text = read_text((fs::path(folder) / room / "scene.json").string());
    if (!text) return text.error();
    h = fnv1a64(room + "\n", h);
    h = fnv1a64(*text, h);
  }
  return digest_text(h);
}

const std::vector<std::string>& committed_training_files() {
  static const std::vector<std::string> files = {"log.csv", "best.txt", "config.txt", "train.txt"};
  return files;
}

const std::vector<std::string>& optional_training_files() {
  static const std::vector<std::string> files = {"machine.txt"};
  return files;
}

namespace {

// The optional_training_files() that `from` has, copied into `to`.
Expected<bool> copy_optional_files(const fs::path& from, const fs::path& to) {
  for (const auto& f : optional_training_files()) {
    if (!fs::is_regular_file(from / f)) continue;
    auto bytes = read_text((from / f).string());
    if (!bytes) return bytes.error();
    if (auto w = write_file_atomic((to / f).string(), *bytes); !w) return w.error();
  }
  return true;
}

}  // namespace

CommittedRun find_committed_run(const std::string& folder, const std::string& name,
                                const std::string& training, const nlohmann::json& key) {
  CommittedRun run;
  const fs::path dir = folder;
  run.records = (dir / (name + ".jsonl.gz")).string();
  run.training = training.empty() ? "" : (dir / "runs" / training).string();
  const std::string key_file = (dir / (name + ".key.json")).string();
  if (!fs::is_regular_file(run.records)) {
    run.why = run.records + " missing";
    return run;
  }
  if (!fs::is_regular_file(key_file)) {
    run.why = key_file + " missing (records of unknown configuration)";
    return run;
  }
  for (const auto& f : training.empty() ? std::vector<std::string>{} : committed_training_files()) {
    if (!fs::is_regular_file(fs::path(run.training) / f)) {
      run.why = (fs::path(run.training) / f).string() + " missing";
      return run;
    }
  }
  std::ifstream in(key_file);
  const auto have = nlohmann::json::parse(in, nullptr, false);
  if (have.is_discarded()) {
    run.state = CommittedRun::State::Differs;
    run.why = key_file + ": not JSON";
    return run;
  }
  run.why = first_difference(key, have);
  run.state = run.why.empty() ? CommittedRun::State::Match : CommittedRun::State::Differs;
  return run;
}

Expected<bool> publish_run(const std::string& folder, const std::string& name,
                           const std::string& training, const std::string& records,
                           const std::string& training_dir, const nlohmann::json& key) {
  const fs::path dir = folder;
  const std::string records_to = (dir / (name + ".jsonl.gz")).string();
  const std::string key_to = (dir / (name + ".key.json")).string();
  auto text = read_maybe_gzip(records);
  if (!text) return text.error();
  if (text->empty()) return make_error(records, "holds no records");
  const CommittedRun there = find_committed_run(folder, name, training, key);
  if (there.state == CommittedRun::State::Match) {
    auto committed = read_maybe_gzip(there.records);
    if (committed && *committed == *text) return false;
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return make_error(folder, "cannot be created: " + ec.message());
  if (!training.empty()) {
    const fs::path to = dir / "runs" / training;
    fs::create_directories(to, ec);
    if (ec) return make_error(to.string(), "cannot be created: " + ec.message());
    for (const auto& f : committed_training_files()) {
      auto bytes = read_text((fs::path(training_dir) / f).string());
      if (!bytes) return bytes.error();
      if (auto w = write_file_atomic((to / f).string(), *bytes); !w) return w.error();
    }
    if (auto copied = copy_optional_files(training_dir, to); !copied) return copied;
  }
  // Records first, the key last: a key only ever stands beside its records.
  // Records already there with the same content stay as they are (a folder
  // committed before keys existed gets only its keys).
  std::error_code gone;
  fs::remove(key_to, gone);
  auto there_now = fs::is_regular_file(records_to) ? read_maybe_gzip(records_to)
                                                   : Expected<std::string>(Error{"none"});
  if (!there_now || *there_now != *text) {
    auto packed = gzip_bytes(*text, records_to);
    if (!packed) return packed.error();
    if (auto w = write_file_atomic(records_to, *packed); !w) return w.error();
  }
  if (auto w = write_file_atomic(key_to, key.dump(2) + "\n"); !w) return w.error();
  return true;
}

Expected<bool> import_run(const CommittedRun& run, const std::string& records_to,
                          const std::string& training_to) {
  auto text = read_maybe_gzip(run.records);
  if (!text) return text.error();
  if (auto w = write_file_atomic(records_to, *text); !w) return w.error();
  if (run.training.empty()) return true;
  std::error_code ec;
  fs::create_directories(training_to, ec);
  if (ec) return make_error(training_to, "cannot be created: " + ec.message());
  for (const auto& f : committed_training_files()) {
    auto file = read_text((fs::path(run.training) / f).string());
    if (!file) return file.error();
    if (auto w = write_file_atomic((fs::path(training_to) / f).string(), *file); !w)
      return w.error();
  }
  return copy_optional_files(run.training, training_to);
}

}  // namespace datnav
