#include "datnav/env/offline_export.h"
#include "datnav/base/categories.h"
#include "datnav/base/file_io.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "hdf5_file.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Adding +0.0 turns -0.0 into +0.0, so "-0.00" is never printed.
std::string fixed2(float v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.2f", double(v) + 0.0);
  return buffer;
}

std::string signed_field(float v) {
  char buffer[32];
  // "+00.62" / "-01.47": sign, at least two integer digits, two decimals.
  const float rounded = std::round(v * 100.0f) / 100.0f + 0.0f;
  std::snprintf(buffer, sizeof buffer, "%+06.2f", double(rounded) + 0.0);
  return buffer;
}

Expected<bool> write_json(const fs::path& path, const json& j, std::uintmax_t& bytes) {
  const std::string text = j.dump();
  auto written = write_file_atomic(path.string(), text);
  if (!written) return written.error();
  bytes += text.size();
  return true;
}

}  // namespace

std::string thor_state_key(const AgentPose& pose, const ProtocolConfig& protocol) {
  const int rotation = (360 - pose.rotation) % 360;
  return fixed2(-pose.x(protocol)) + "|" + fixed2(pose.z(protocol)) + "|" +
         std::to_string(rotation) + "|" + std::to_string(pose.horizon);
}

std::string thor_object_id(const CachedObject& object) {
  return object.category + "|" + signed_field(-object.centre.x()) + "|" +
         signed_field(object.centre.y()) + "|" + signed_field(object.centre.z());
}

std::string thor_scene_name(const std::string& room_type, int floorplan) {
  if (room_type == kApartmentRoomType) {
    // RoboTHOR's names: 12 train layouts and 3 val layouts with 5 furnishings
    // each (FloorPlan_Train1_1 ... FloorPlan_Train12_5, FloorPlan_Val1_1 ...
    // FloorPlan_Val3_5) for apartments 1-60 and 61-75; test apartments 76-89
    // likewise as FloorPlan_Test1_1 ... FloorPlan_Test3_4.
    if (floorplan < 1 || floorplan > 89) return "";
    const char* set = floorplan <= 60 ? "Train" : floorplan <= 75 ? "Val" : "Test";
    const int first = floorplan <= 60 ? 1 : floorplan <= 75 ? 61 : 76;
    const int index = floorplan - first;
    return std::string("FloorPlan_") + set + std::to_string(index / 5 + 1) + "_" +
           std::to_string(index % 5 + 1);
  }
  if (floorplan < 1 || floorplan > 99) return "";
  const int base = room_type == "kitchen"       ? 0
                   : room_type == "living_room" ? 200
                   : room_type == "bedroom"     ? 300
                   : room_type == "bathroom"    ? 400
                                                : -1;
  if (base < 0) return "";
  return "FloorPlan" + std::to_string(base + floorplan);
}

namespace {

// graph.json: networkx node_link_data of the DiGraph of action transitions.
Expected<bool> write_graph(const StateCache& cache, const std::vector<std::string>& keys,
                           const fs::path& dir, OfflineExportSummary& summary) {
  const int n = cache.state_count();
  json nodes = json::array(), links = json::array();
  for (int s = 0; s < n; ++s) {
    nodes.push_back({{"id", keys[s]}});
    std::set<int> targets;
    for (Action a : kAllActions) {
      if (a == Action::Done) continue;
      const int t = cache.next(s, a);
      if (t != s && targets.insert(t).second)
        links.push_back({{"source", keys[s]}, {"target", keys[t]}});
    }
  }
  auto w = write_json(dir / "graph.json",
                      {{"directed", true},
                       {"multigraph", false},
                       {"graph", json::object()},
                       {"nodes", nodes},
                       {"links", links}},
                      summary.bytes);
  if (!w) return w.error();
  summary.files.emplace_back("graph.json");
  return true;
}

// grid.json: reachable positions {x, y, z}; y is the agent's centre height.
Expected<bool> write_grid(const StateCache& cache, const std::vector<std::string>& /*keys*/,
                          const fs::path& dir, OfflineExportSummary& summary) {
  const int n = cache.state_count();
  const ProtocolConfig& protocol = cache.protocol;
  json grid = json::array();
  const int per_position = protocol.rotation_count() * protocol.horizon_count();
  for (int s = 0; s < n; s += per_position) {
    const AgentPose& p = cache.poses[s];
    grid.push_back({{"x", std::stod(fixed2(-p.x(protocol)))},
                    {"y", double(p.floor_y) + 0.5 * double(protocol.body.height)},
                    {"z", std::stod(fixed2(p.z(protocol)))}});
  }
  auto w = write_json(dir / "grid.json", grid, summary.bytes);
  if (!w) return w.error();
  summary.files.emplace_back("grid.json");
  return true;
}

// visible_object_map_1.5.json: object id -> states it is visible from (ray test).
Expected<bool> write_visibility_map(const StateCache& cache, const std::vector<std::string>& keys,
                                    const fs::path& dir, OfflineExportSummary& summary) {
  const int n = cache.state_count();
  std::vector<json> lists(cache.objects.size(), json::array());
  for (int s = 0; s < n; ++s) {
    for (int k = cache.ray_offsets[s]; k < cache.ray_offsets[s + 1]; ++k)
      lists[cache.ray_objects[k]].push_back(keys[s]);
  }
  json map = json::object();
  for (std::size_t o = 0; o < cache.objects.size(); ++o) map[summary.object_ids[o]] = lists[o];
  auto w = write_json(dir / "visible_object_map_1.5.json", map, summary.bytes);
  if (!w) return w.error();
  summary.files.emplace_back("visible_object_map_1.5.json");
  return true;
}

// optimal_action.json: state -> {category: action index} for every category
// of the cache's target set (the 22 of ai2thor), kOptimalActionAbsent where the target is absent
// or cannot be reached (the original codes index it by any target and raise KeyError on a missing
// one).
Expected<bool> write_optimal_actions(const StateCache& cache, const std::vector<std::string>& keys,
                                     const fs::path& dir, OfflineExportSummary& summary) {
  const int n = cache.state_count();
  json map = json::object();
  const TargetSet& categories = cache.targets();
  const int rows = categories.size();
  for (int s = 0; s < n; ++s) {
    json row = json::object();
    for (int c = 0; c < rows; ++c) {
      const std::size_t k = std::size_t(s) * rows + c;
      // An action index 0..5 or -1: a small signed number, not a character.
      const int a = cache.optimal_action[k];  // NOLINT(bugprone-signed-char-misuse)
      row[std::string(categories[c])] = a >= 0 ? a : kOptimalActionAbsent;
    }
    map[keys[s]] = std::move(row);
  }
  auto w = write_json(dir / "optimal_action.json", map, summary.bytes);
  if (!w) return w.error();
  summary.files.emplace_back("optimal_action.json");
  return true;
}

// Detection features: per state [K, 264] rows of the present detections.
Expected<bool> write_detection_features(const StateCache& cache,
                                        const std::vector<std::string>& keys, const fs::path& dir,
                                        bool learned_rows, OfflineExportSummary& summary) {
  if (cache.render_size <= 0) return true;
  const int n = cache.state_count();
  std::error_code ec;
  const std::string path = (dir / kDetectionFeatureFile).string();
  auto file = hdf5::File::create(path);
  if (!file) return file.error();
  std::vector<float> rows;
  for (int s = 0; s < n; ++s) {
    rows.clear();
    const int categories = cache.target_count();
    for (int c = 0; c < categories; ++c) {
      const std::size_t k = std::size_t(s) * categories + c;
      if (learned_rows ? !cache.learned->present[k] : cache.det_object[k] < 0) continue;
      const std::size_t at = rows.size();
      rows.resize(at + kDetectionFeatureColumns, 0.0f);
      if (learned_rows) {
        const StateCache::LearnedRows& l = *cache.learned;
        const int dims = std::min(cache.learned_appearance, 256);
        for (int j = 0; j < dims; ++j)
          rows[at + j] = l.appearance[k * cache.learned_appearance + j];
        rows[at + 256] = l.confidence[k];
        for (int j = 0; j < 4; ++j) rows[at + 260 + j] = l.box[k * 4 + j];
      } else {
        rows[at + 256] = cache.det_confidence[k];
        for (int j = 0; j < 4; ++j) rows[at + 260 + j] = float(cache.det_box[k * 4 + j]);
      }
      rows[at + 257] = float(c + 1);
    }
    const hsize_t count = rows.size() / kDetectionFeatureColumns;
    // Mostly-zero rows (no DETR features): gzip keeps the file small.
    auto w = file->write(keys[s], {count, hsize_t(kDetectionFeatureColumns)}, rows.data(),
                         {count, hsize_t(kDetectionFeatureColumns)}, 4);
    if (!w) return w.error();
  }
  auto closed = file->close();
  if (!closed) return closed.error();
  summary.bytes += fs::file_size(path, ec);
  summary.files.emplace_back(kDetectionFeatureFile);
  // The same rows under the name DOA's and HOZ's codes open: a hard link
  // (no extra space), else a copy.
  const fs::path other = dir / kDetectionFeatureFileDoa;
  fs::remove(other, ec);
  fs::create_hard_link(path, other, ec);
  if (ec) {
    ec.clear();
    fs::copy_file(path, other, ec);
    if (ec) return make_error(other.string(), "cannot be written: " + ec.message());
  }
  summary.files.emplace_back(kDetectionFeatureFileDoa);
  return true;
}

// images.hdf5: per state [H, W, 3] uint8.
Expected<bool> write_images(const StateCache& cache, const std::vector<std::string>& keys,
                            const fs::path& dir, OfflineExportSummary& summary) {
  if (cache.image_size <= 0) return true;
  const int n = cache.state_count();
  std::error_code ec;
  auto reader = StateImageReader::open(cache);
  if (!reader) return reader.error();
  const std::string path = (dir / "images.hdf5").string();
  auto file = hdf5::File::create(path);
  if (!file) return file.error();
  std::vector<std::uint8_t> rgb;
  const hsize_t side = hsize_t(cache.image_size);
  for (int s = 0; s < n; ++s) {
    auto r = reader->read(s, rgb);
    if (!r) return r.error();
    auto w = file->write(keys[s], {side, side, 3}, rgb.data(), {side, side, 3}, 4);
    if (!w) return w.error();
  }
  auto closed = file->close();
  if (!closed) return closed.error();
  summary.bytes += fs::file_size(path, ec);
  summary.files.emplace_back("images.hdf5");
  return true;
}

// datnav_scene.json: where this folder came from and how to map it back.
Expected<bool> write_scene_record(const StateCache& cache, const std::vector<std::string>& /*keys*/,
                                  const fs::path& dir, OfflineExportSummary& summary) {
  const int n = cache.state_count();
  json objects = json::array();
  for (std::size_t o = 0; o < cache.objects.size(); ++o)
    objects.push_back({{"thor_id", summary.object_ids[o]},
                       {"datnav_id", cache.objects[o].id},
                       {"category", cache.objects[o].category}});
  auto w = write_json(dir / "datnav_scene.json",
                      {{"scene_id", cache.info.scene_id},
                       {"room_type", cache.info.room_type},
                       {"split", cache.info.split},
                       {"floorplan", cache.info.floorplan},
                       {"states", n},
                       {"image_size", cache.image_size},
                       {"render_size", cache.render_size},
                       {"frame", "x_thor = -x, z_thor = z, rotation_thor = (360 - rotation) % 360"},
                       {"objects", objects}},
                      summary.bytes);
  if (!w) return w.error();
  summary.files.emplace_back("datnav_scene.json");
  return true;
}

}  // namespace

Expected<OfflineExportSummary> export_offline_scene(const StateCache& cache,
                                                    const std::string& out_dir, bool learned_rows) {
  if (learned_rows && !cache.learned)
    return make_error(out_dir, "the learned detector's rows are not loaded (load_learned_rows)");
  OfflineExportSummary summary;
  const fs::path dir(out_dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return make_error(out_dir, "cannot be created: " + ec.message());
  const int n = cache.state_count();
  const ProtocolConfig& protocol = cache.protocol;
  summary.states = n;
  std::vector<std::string> keys(n);
  for (int s = 0; s < n; ++s) keys[s] = thor_state_key(cache.poses[s], protocol);
  // Object ids, made unique by a suffix when two objects of one category share a centre.
  std::set<std::string> used;
  for (const CachedObject& o : cache.objects) {
    std::string id = thor_object_id(o);
    for (int k = 2; used.count(id); ++k) id = thor_object_id(o) + "|" + std::to_string(k);
    used.insert(id);
    summary.object_ids.push_back(id);
  }
  for (auto* write : {&write_graph, &write_grid, &write_visibility_map, &write_optimal_actions}) {
    if (auto ok = write(cache, keys, dir, summary); !ok) return ok.error();
  }
  if (auto ok = write_detection_features(cache, keys, dir, learned_rows, summary); !ok)
    return ok.error();
  for (auto* write : {&write_images, &write_scene_record}) {
    if (auto ok = write(cache, keys, dir, summary); !ok) return ok.error();
  }
  return summary;
}

}  // namespace datnav
