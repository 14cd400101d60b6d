#include "datnav/scenes/library.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include "datnav/base/categories.h"
#include "datnav/base/worker_pool.h"
#include "datnav/scenes/apartment_generator.h"
#include "datnav/scenes/sh3d_catalog.h"

namespace datnav::scenes {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, sep)) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// One scene of the library.
struct Job {
  bool apartment = false;
  GenerateConfig room;
  ApartmentConfig flat;
};

std::vector<int> every(int n) {
  std::vector<int> all(static_cast<std::size_t>(n));
  for (int f = 0; f < n; ++f) all[static_cast<std::size_t>(f)] = f + 1;
  return all;
}

// The rooms (types in order, floorplans ascending), then the apartments.
std::vector<Job> library_jobs(const LibraryConfig& config) {
  std::vector<Job> jobs;
  for (RoomType type : config.types.rooms) {
    for (int floorplan :
         config.floorplans.empty() ? every(kFloorplansPerType) : config.floorplans) {
      Job j;
      j.room.type = type;
      j.room.floorplan = floorplan;
      j.room.seed = config.seed;
      j.room.textures = config.textures;
      j.room.doors = config.doors;
      j.room.windows = config.windows;
      jobs.push_back(j);
    }
  }
  if (config.types.apartments) {
    for (int floorplan :
         config.floorplans.empty() ? every(kApartmentFloorplans) : config.floorplans) {
      Job j;
      j.apartment = true;
      j.flat.floorplan = floorplan;
      j.flat.seed = config.seed;
      j.flat.textures = config.textures;
      jobs.push_back(j);
    }
  }
  return jobs;
}

// The output folder, created and checked writable before any scene is generated.
Expected<bool> prepare_out(const std::string& out) {
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out)) {
    return make_error(out, "cannot create the output folder" + (ec ? ": " + ec.message() : ""));
  }
  const fs::path probe = fs::path(out) / ".datnav-write-test";
  std::ofstream test(probe);
  if (!test) return make_error(out, "output folder is not writable");
  test.close();
  fs::remove(probe, ec);
  return true;
}

}  // namespace

Expected<LibraryTypes> parse_library_types(const std::string& text) {
  LibraryTypes out;
  for (const auto& name : split(text, ',')) {
    if (name == kApartmentType) {
      out.apartments = true;
      continue;
    }
    const auto type = parse_room_type(name);
    if (!type) {
      return make_error("--types",
                        "unknown room type \"" + name +
                            "\" (expected kitchen, living_room, bedroom, bathroom or apartment)");
    }
    if (std::find(out.rooms.begin(), out.rooms.end(), *type) == out.rooms.end())
      out.rooms.push_back(*type);
  }
  if (out.rooms.empty() && !out.apartments) return make_error("--types", "no room type given");
  return out;
}

Expected<std::vector<int>> parse_floorplans(const std::string& text, int last) {
  std::vector<int> out;
  for (const auto& item : split(text, ',')) {
    const auto dash = item.find('-');
    const std::string first = item.substr(0, dash);
    const std::string second = dash == std::string::npos ? first : item.substr(dash + 1);
    const auto digits = [](const std::string& t) {
      return !t.empty() && t.size() < 6 &&
             std::all_of(t.begin(), t.end(), [](char c) { return c >= '0' && c <= '9'; });
    };
    if (!digits(first) || !digits(second)) {
      return make_error("--floorplans", "\"" + item + "\" is not a number or a range like 1-30");
    }
    const int a = std::stoi(first), b = std::stoi(second);
    if (a < 1 || b > last || a > b) {
      return make_error("--floorplans", "\"" + item + "\" is out of range (floorplans are 1-" +
                                            std::to_string(last) + ")");
    }
    for (int f = a; f <= b; ++f) {
      if (std::find(out.begin(), out.end(), f) == out.end()) out.push_back(f);
    }
  }
  if (out.empty()) return make_error("--floorplans", "no floorplan given");
  std::sort(out.begin(), out.end());
  return out;
}

Expected<std::unique_ptr<AssetPack>> open_asset_pack(const std::string& name,
                                                     const std::string& assets) {
  if (name == "builtin" || (name == "auto" && sh3d_archives(assets).empty()))
    return make_builtin_pack();
  return make_sh3d_pack(assets);
}

Expected<LibrarySummary> generate_library(AssetPack& pack, const LibraryConfig& config,
                                          const LibraryCallbacks& callbacks) {
  if (auto ready = prepare_out(config.out); !ready) return ready.error();
  const std::vector<Job> jobs = library_jobs(config);
  if (callbacks.starting) callbacks.starting(jobs.size());
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  WorkQueue queue(jobs.size());
  std::atomic<bool> failed{false};
  std::mutex mutex;
  LibrarySummary summary;
  std::size_t sum_triangles = 0;
  auto worker = [&](int) {
    while (!failed) {
      const auto next = queue.next();
      if (!next) break;
      const Job& job = jobs[*next];
      std::string name;
      std::size_t triangles = 0;
      Expected<std::string> written = std::string();
      if (job.apartment) {
        auto flat = generate_apartment(pack, job.flat);
        written = flat ? write_apartment(*flat, config.out) : Expected<std::string>(flat.error());
        if (flat) name = flat->scene.name, triangles = flat->scene.triangle_count();
      } else {
        auto room = generate_room(pack, job.room);
        written = room ? write_room(*room, config.out) : Expected<std::string>(room.error());
        if (room) name = room->scene.name, triangles = room->scene.triangle_count();
      }
      std::lock_guard lock(mutex);
      if (!written) {
        summary.errors.push_back(written.error().message);
        failed = true;
        continue;
      }
      summary.max_triangles = std::max(summary.max_triangles, triangles);
      sum_triangles += triangles;
      ++summary.written;
      if (callbacks.progress) callbacks.progress({summary.written, jobs.size(), name, elapsed()});
    }
  };
  int threads =
      config.threads > 0 ? config.threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::clamp(threads, 1, static_cast<int>(jobs.size()));
  run_workers(threads, worker);
  summary.threads = threads;
  summary.seconds = elapsed();
  summary.mean_triangles = sum_triangles / std::max<std::size_t>(summary.written, 1);
  return summary;
}

}  // namespace datnav::scenes
