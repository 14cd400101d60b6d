#include "datnav/eval/episodes.h"

#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <type_traits>

#include "datnav/agent/agent.h"
#include "datnav/base/categories.h"
#include "datnav/base/file_io.h"
#include "datnav/base/json_checked.h"
#include "datnav/nav/world.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

int trailing_number(const std::string& name) {
  std::size_t i = name.size();
  while (i > 0 && std::isdigit(static_cast<unsigned char>(name[i - 1]))) --i;
  if (i == name.size()) return 0;
  return std::stoi(name.substr(i, 6));
}

}  // namespace

std::string split_of_floorplan(int floorplan) {
  if (floorplan >= 1 && floorplan <= 20) return "train";
  if (floorplan >= 21 && floorplan <= 30) return floorplan % 2 ? "val" : "test";
  return "unknown";
}

Expected<std::string> read_maybe_gzip(const std::string& file) {
  if (!fs::is_regular_file(file)) return make_error(file, "no such file");
  gzFile in = gzopen(file.c_str(), "rb");  // reads plain files transparently too
  if (!in) return make_error(file, "cannot be opened");
  std::string text;
  char buffer[1 << 16];
  int n;
  while ((n = gzread(in, buffer, sizeof buffer)) > 0) text.append(buffer, n);
  int error = 0;
  const char* message = gzerror(in, &error);
  const bool failed = n < 0 || (error != Z_OK && error != Z_BUF_ERROR);
  const std::string why = message ? message : "";
  gzclose(in);
  if (failed) return make_error(file, "corrupt gzip data: " + why);
  return text;
}

Expected<std::vector<SceneEntry>> discover_scenes(const std::string& dir) {
  if (!fs::is_directory(dir)) return make_error(dir, "scene folder not found");
  std::vector<SceneEntry> out;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const fs::path json_path = entry.path() / "scene.json";
    if (!entry.is_directory() || !fs::exists(json_path)) continue;
    std::ifstream in(json_path, std::ios::binary);
    if (!in) return make_error(json_path.string(), "cannot be read: " + describe_errno(errno));
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    auto parsed = parse_json_checked(text, json_path.string());
    if (!parsed) return parsed.error();
    const json& j = *parsed;
    if (!j.is_object()) return make_error(json_path.string(), "must be a JSON object");
    SceneEntry s;
    s.scene_id = entry.path().filename().string();
    s.path = entry.path().string();
    s.room_type = j.value("room_type", "");
    const json meta = j.value("metadata", json::object());
    s.floorplan =
        meta.is_object() && meta.contains("floorplan") && meta["floorplan"].is_number_integer()
            ? meta["floorplan"].get<int>()
            : trailing_number(s.scene_id);
    s.split = meta.is_object() && meta.contains("split") && meta["split"].is_string()
                  ? meta["split"].get<std::string>()
                  : split_of_floorplan(s.floorplan);
    if (meta.is_object() && meta.contains("reachable_positions") &&
        meta["reachable_positions"].is_number_integer())
      s.reachable_positions = meta["reachable_positions"].get<int>();
    out.push_back(s);
  }
  if (out.empty()) return make_error(dir, "holds no scene folders (sub-folders with a scene.json)");
  std::sort(out.begin(), out.end(),
            [](const SceneEntry& a, const SceneEntry& b) { return a.scene_id < b.scene_id; });
  return out;
}

Expected<std::vector<Episode>> generate_episodes(const std::vector<SceneEntry>& scenes,
                                                 const EpisodeGenConfig& config) {
  if (config.per_type <= 0) return make_error("--per-type", "must be positive");
  std::vector<Episode> episodes;
  WorldOptions options;
  options.protocol = config.protocol;
  options.load.decode_textures = false;  // episodes depend on geometry only
  // The single-room types in their order, then apartments (so that a library
  // of single rooms gives the same episodes as before apartments existed).
  std::vector<std::string> types;
  for (int t = 0; t < kNumRoomTypes; ++t)
    types.emplace_back(room_type_name(static_cast<RoomType>(t)));
  types.emplace_back(kApartmentRoomType);
  for (const std::string& type : types) {
    std::vector<const SceneEntry*> pool;
    for (const auto& s : scenes) {
      if (s.room_type == type && s.split == config.split) pool.push_back(&s);
    }
    if (pool.empty()) continue;
    // Per scene: its world and, per eligible category, the distance field.
    struct Candidate {
      std::unique_ptr<World> world;
      std::vector<std::string> categories;
      std::vector<std::vector<int>> distance;
    };
    std::vector<Candidate> candidates;
    for (const SceneEntry* s : pool) {
      auto world = open_world(s->path, options);
      if (!world) return world.error();
      Candidate c;
      for (auto target : targets_of_room_type(type)) {
        const std::string name(target);
        const auto goal =
            (*world)->visibility.states_seeing((*world)->physics, (*world)->graph, name);
        if (std::find(goal.begin(), goal.end(), 1) == goal.end())
          continue;  // absent or never visible
        c.categories.push_back(name);
        c.distance.push_back(distances_to_goal((*world)->graph, goal));
      }
      c.world = std::move(world).value();
      if (!c.categories.empty()) candidates.push_back(std::move(c));
    }
    if (candidates.empty())
      return make_error(type, "no " + config.split + " scene has a visible target");
    for (int k = 0; k < config.per_type; ++k) {
      const std::string key = config.split + "/" + type;
      auto draw = [&](std::uint64_t what, std::size_t n) {
        return static_cast<std::size_t>(
            keyed_random(config.seed, key, std::uint64_t(k) * 8 + what) % n);
      };
      Candidate& c = candidates[draw(0, candidates.size())];
      const std::size_t cat = draw(1, c.categories.size());
      std::vector<int> starts;  // L* >= 2: not already seeing the target, but able to reach it
      for (int s = 0; s < c.world->graph.state_count(); ++s) {
        if (c.distance[cat][s] >= 1) starts.push_back(s);
      }
      if (starts.empty()) return make_error(type, "no start state for " + c.categories[cat]);
      const int start = starts[draw(2, starts.size())];
      std::vector<std::uint8_t> goal(c.world->graph.state_count(), 0);
      for (int s = 0; s < c.world->graph.state_count(); ++s) goal[s] = c.distance[cat][s] == 0;
      const PathResult path = shortest_path(c.world->graph, start, goal);
      Episode e;
      char id[64];
      std::snprintf(id, sizeof id, "%s_%s_%04d", config.split.c_str(), type.c_str(), k);
      e.episode_id = id;
      e.scene_id = fs::path(c.world->scene->source).parent_path().filename().string();
      e.room_type = type;
      e.object_category = c.categories[cat];
      e.start = c.world->graph.pose(start);
      e.start_x = e.start.x(config.protocol);
      e.start_y = e.start.floor_y;
      e.start_z = e.start.z(config.protocol);
      e.optimal_actions = path.optimal_actions;
      e.geodesic_distance = path.length_m;
      episodes.push_back(e);
    }
  }
  if (episodes.empty())
    return make_error("scenes", "no scene belongs to the " + config.split + " split");
  return episodes;
}

Expected<std::string> write_episodes(const std::vector<Episode>& episodes, const std::string& file,
                                     const EpisodeGenConfig& config) {
  json root;
  root["episodes"] = json::array();
  for (const auto& e : episodes) {
    const float half = e.start.rotation * float(M_PI) / 360.0f;
    root["episodes"].push_back(
        {{"episode_id", e.episode_id},
         {"scene_id", e.scene_id},
         {"room_type", e.room_type},
         {"object_category", e.object_category},
         {"start_position", {e.start_x, e.start_y, e.start_z}},
         {"start_rotation",
          {0.0, std::sin(half), 0.0, std::cos(half)}},  // quaternion x, y, z, w about +y
         {"start_pose",
          {{"x", e.start_x},
           {"z", e.start_z},
           {"rotation", e.start.rotation},
           {"horizon", e.start.horizon}}},
         {"info",
          {{"geodesic_distance", e.geodesic_distance}, {"optimal_actions", e.optimal_actions}}}});
  }
  // The target set(s) of the episodes' room types: one set gives its own rows
  // (single rooms: the 22 of ai2thor, as before target sets); several give
  // their union, each category numbered once in the order of target_sets().
  std::vector<const TargetSet*> used;
  for (const auto& e : episodes) {
    const TargetSet* set = &target_set_of_room_type(e.room_type);
    if (std::find(used.begin(), used.end(), set) == used.end()) used.push_back(set);
  }
  if (used.empty()) used.push_back(&ai2thor_target_set());
  json categories = json::object();
  int next_id = 0;
  for (const TargetSet* set : target_sets()) {
    if (std::find(used.begin(), used.end(), set) == used.end()) continue;
    for (auto c : set->categories) {
      if (!categories.contains(std::string(c))) categories[std::string(c)] = next_id++;
    }
  }
  root["category_to_task_category_id"] = categories;
  root["datnav"] = {{"format", "datnav-episodes/1"},
                    {"split", config.split},
                    {"per_type", config.per_type},
                    {"seed", config.seed},
                    {"grid_size", config.protocol.grid_size}};
  const std::string tmp = file + ".tmp";
  gzFile out = gzopen(tmp.c_str(), "wb9");
  if (!out) return make_error(file, "cannot be written");
  const std::string text = root.dump() + "\n";
  const int written = gzwrite(out, text.data(), static_cast<unsigned>(text.size()));
  const int closed = gzclose(out);
  const int err = errno;
  if (closed != Z_OK || written != static_cast<int>(text.size())) {
    std::remove(tmp.c_str());
    return make_error(file, "write failed: " + describe_errno(err));
  }
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) return make_error(file, "cannot be written: " + ec.message());
  return file;
}

Expected<std::vector<Episode>> read_episodes(const std::string& file) {
  auto text = read_maybe_gzip(file);
  if (!text) return text.error();
  auto parsed = parse_json_checked(*text, file);
  if (!parsed) return parsed.error();
  json& root = *parsed;
  if (!root.is_object() || !root.contains("episodes") || !root["episodes"].is_array()) {
    return make_error(file, "expected an object with an \"episodes\" array");
  }
  std::vector<Episode> out;
  std::set<std::string> ids;
  for (std::size_t i = 0; i < root["episodes"].size(); ++i) {
    const json& j = root["episodes"][i];
    std::string where = "episode " + std::to_string(i);
    try {
      Episode e;
      e.episode_id = j.at("episode_id").get<std::string>();
      where = "episode \"" + e.episode_id + "\"";
      e.scene_id = j.at("scene_id").get<std::string>();
      e.room_type = j.value("room_type", "");
      e.object_category = j.at("object_category").get<std::string>();
      const json& pose = j.at("start_pose");
      const std::string field = "episodes[" + std::to_string(i) + "]";
      // Every number range-checked, naming the episode and the field.
      auto number = [&](const json& v, const std::string& name, auto& out) -> Expected<bool> {
        using T = std::decay_t<decltype(out)>;
        const std::string f = field + "." + name + " (" + where + ")";
        if constexpr (std::is_same_v<T, int>) {
          auto got = json_int(v, file, f);
          if (!got) return got.error();
          out = *got;
        } else {
          auto got = json_float(v, file, f);
          if (!got) return got.error();
          out = static_cast<T>(*got);
        }
        return true;
      };
      for (auto checked : {number(pose.at("x"), "start_pose.x", e.start_x),
                           number(pose.at("z"), "start_pose.z", e.start_z),
                           number(pose.at("rotation"), "start_pose.rotation", e.start.rotation),
                           number(pose.at("horizon"), "start_pose.horizon", e.start.horizon),
                           number(j.at("info").at("optimal_actions"), "info.optimal_actions",
                                  e.optimal_actions)}) {
        if (!checked) return checked.error();
      }
      if (j.contains("start_position")) {
        auto y = number(j["start_position"].at(1), "start_position[1]", e.start_y);
        if (!y) return y.error();
      }
      if (j["info"].contains("geodesic_distance")) {
        auto g =
            number(j["info"]["geodesic_distance"], "info.geodesic_distance", e.geodesic_distance);
        if (!g) return g.error();
      }
      if (!is_target_in_any_set(e.object_category)) {
        return make_error(file, where + ": unknown target category \"" + e.object_category + "\"");
      }
      if (!std::isfinite(e.start_x) || !std::isfinite(e.start_z))
        return make_error(file, where + ": non-finite start");
      if (e.optimal_actions < 1)
        return make_error(file, where + ": info.optimal_actions must be >= 1");
      if (!ids.insert(e.episode_id).second)
        return make_error(file, where + ": duplicate episode_id");
      out.push_back(e);
    } catch (const json::exception& ex) {
      return make_error(file, where + ": " + ex.what());
    }
  }
  if (out.empty()) return make_error(file, "holds no episodes");
  return out;
}

Expected<bool> validate_against(std::vector<Episode>& episodes,
                                const std::vector<SceneEntry>& scenes,
                                const ProtocolConfig& protocol, const std::string& file) {
  std::map<std::string, const SceneEntry*> by_id;
  for (const auto& s : scenes) by_id[s.scene_id] = &s;
  std::map<std::string, std::unique_ptr<World>> worlds;
  WorldOptions options;
  options.protocol = protocol;
  for (auto& e : episodes) {
    const auto it = by_id.find(e.scene_id);
    if (it == by_id.end())
      return make_error(file,
                        "episode \"" + e.episode_id + "\": unknown scene \"" + e.scene_id + "\"");
    auto& world = worlds[e.scene_id];
    if (!world) {
      auto opened = open_world(it->second->path, options);
      if (!opened) return opened.error();
      world = std::move(opened).value();
    }
    // Beyond a million grid cells no scene reaches (and lround would overflow an int).
    if (!(std::abs(e.start_x / protocol.grid_size) < 1e6f) ||
        !(std::abs(e.start_z / protocol.grid_size) < 1e6f))
      return make_error(file, "episode \"" + e.episode_id + "\": start " +
                                  std::to_string(e.start_x) + ", " + std::to_string(e.start_z) +
                                  " is outside scene \"" + e.scene_id + "\"");
    e.start.ix = static_cast<int>(std::lround(e.start_x / protocol.grid_size));
    e.start.iz = static_cast<int>(std::lround(e.start_z / protocol.grid_size));
    const int state = world->graph.state_of(e.start);
    if (state < 0) {
      return make_error(file, "episode \"" + e.episode_id + "\": start " +
                                  state_key(e.start, protocol) +
                                  " is not a reachable state of scene \"" + e.scene_id + "\"");
    }
    e.start.floor_y = world->graph.pose(state).floor_y;
  }
  return true;
}

}  // namespace datnav
