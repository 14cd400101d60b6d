// gen-scenes and scene-stats: the procedural scene library.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "datnav/nav/world.h"
#include "datnav/scenes/apartment_generator.h"
#include "datnav/scenes/library.h"
#include "datnav/scenes/room_generator.h"
#include "datnav/scenes/sh3d_catalog.h"

namespace datnav::cli {
namespace {

namespace fs = std::filesystem;

struct GenArgs {
  std::string out;
  std::string types = "kitchen,living_room,bedroom,bathroom";
  std::string floorplans;  // "": every floorplan of each type
  std::uint64_t seed = 0;
  std::string pack = "auto";
  std::string assets = scenes::kSh3dFurnitureDir;
  int jobs = 0;
  bool quiet = false;
  std::string textures = "on";
  std::string doors = "opening", windows = "opening";
};

void progress(std::size_t done, std::size_t total, const std::string& last, double seconds) {
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(kWidth * done / std::max<std::size_t>(total, 1));
  std::cerr << "\r[" << std::string(filled, '#') << std::string(kWidth - filled, ' ') << "] "
            << done << "/" << total << "  " << std::fixed << std::setprecision(1) << seconds
            << " s  " << std::left << std::setw(16) << last << std::right << std::flush;
}

}  // namespace

Runner add_gen_scenes(CLI::App& app) {
  auto* command = app.add_subcommand(
      "gen-scenes",
      "Generate the scene library: rooms of 4 types x 30 floorplans (and apartments of 5-8 such "
      "rooms joined by doorways, 89 floorplans) furnished with Sweet Home 3D models (or the "
      "builtin primitive pack), settled with Bullet, written as scene folders");
  auto args = std::make_shared<GenArgs>();
  command->add_option("--out", args->out, "Output folder (one subfolder per room)")->required();
  command
      ->add_option("--types", args->types,
                   "Room types, comma separated (kitchen, living_room, bedroom, bathroom; "
                   "apartment for multi-room apartments)")
      ->capture_default_str();
  command->add_option("--floorplans", args->floorplans,
                      "Floorplans, e.g. 1-30 or 1,5,21-25 (default: every floorplan: 1-30 of "
                      "each room type, 1-89 of apartments)");
  command->add_option("--seed", args->seed, "Library seed")->capture_default_str();
  command
      ->add_option("--pack", args->pack,
                   "Asset pack: sh3d (sweethome3d-furniture), builtin (primitives) or auto "
                   "(sh3d when installed)")
      ->check(CLI::IsMember({"auto", "sh3d", "builtin"}))
      ->capture_default_str();
  command->add_option("--assets", args->assets, "Folder of the .sh3f archives")
      ->capture_default_str();
  command->add_option("--jobs", args->jobs, "Worker threads (0: one per core)")
      ->check(CLI::Range(0, 256));
  command
      ->add_option("--textures", args->textures,
                   "on: furniture keeps its models' textures and floors and walls get procedural "
                   "ones (every room of an apartment its own); off: plain colours, the look of "
                   "the library before textures (the same layouts)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  command
      ->add_option("--doors", args->doors,
                   "Single rooms' doors: opening (onto a short corridor stub the agent can walk "
                   "into, closed by the door panel) or panel (a door panel on the closed wall, "
                   "the library before openings)")
      ->check(CLI::IsMember({"opening", "panel"}))
      ->capture_default_str();
  command
      ->add_option("--windows", args->windows,
                   "Single rooms' windows: opening (framed, onto an outdoor backdrop) or panel (a "
                   "window panel on the closed wall)")
      ->check(CLI::IsMember({"opening", "panel"}))
      ->capture_default_str();
  command->add_flag("--quiet", args->quiet, "No progress bar");
  return [args]() {
    const auto types = scenes::parse_library_types(args->types);
    if (!types) return fail(types.error().message);
    // Apartments alone number 1-89; with single rooms, floorplans are 1-30.
    const int last =
        types->rooms.empty() ? scenes::kApartmentFloorplans : scenes::kFloorplansPerType;
    scenes::LibraryConfig config;
    config.out = args->out;
    config.types = *types;
    if (!args->floorplans.empty()) {
      auto floorplans = scenes::parse_floorplans(args->floorplans, last);
      if (!floorplans) return fail(floorplans.error().message);
      config.floorplans = std::move(floorplans).value();
    }
    auto pack = scenes::open_asset_pack(args->pack, args->assets);
    if (!pack) return fail(pack.error().message);
    config.seed = args->seed;
    config.textures = args->textures == "on";
    config.doors = args->doors == "panel" ? scenes::DoorStyle::Panel : scenes::DoorStyle::Opening;
    config.windows =
        args->windows == "panel" ? scenes::WindowStyle::Panel : scenes::WindowStyle::Opening;
    config.threads = args->jobs;
    scenes::LibraryCallbacks callbacks;
    callbacks.starting = [&](std::size_t total) {
      std::cout << "generating " << total << (types->apartments ? " scenes" : " rooms")
                << " with the " << (*pack)->name() << " asset pack into " << args->out << "\n";
    };
    if (!args->quiet) {
      callbacks.progress = [](const scenes::LibraryProgress& p) {
        progress(p.done, p.total, p.last, p.seconds);
      };
    }
    auto summary = scenes::generate_library(**pack, config, callbacks);
    if (!summary) return fail(summary.error().message);
    if (!args->quiet) std::cerr << "\n";
    const auto& errors = summary->errors;
    if (!errors.empty()) {
      for (std::size_t e = 1; e < errors.size(); ++e) std::cerr << "datnav: " << errors[e] << "\n";
      return fail(errors.front());
    }
    std::cout << std::fixed << std::setprecision(1) << "wrote " << summary->written
              << (types->apartments ? " scenes in " : " rooms in ") << summary->seconds << " s ("
              << summary->threads << " threads, pack " << (*pack)->name()
              << (types->apartments ? "); triangles per scene: mean "
                                    : "); triangles per room: mean ")
              << summary->mean_triangles << ", max " << summary->max_triangles << "\n";
    return 0;
  };
}

namespace {

struct RoomStats {
  std::string name, type, split, pack;
  double floor_area = 0;
  int positions = 0, objects = 0, targets_present = 0, targets_expected = 0;
  std::size_t triangles = 0;
  std::vector<std::string> missing, invisible;
};

Expected<RoomStats> room_stats(const fs::path& folder) {
  auto world = open_world(folder.string());
  if (!world) return world.error();
  const World& w = **world;
  RoomStats s;
  s.name = folder.filename().string();
  s.type = w.scene->room_type.value_or("");
  s.positions = w.graph.position_count();
  s.objects = static_cast<int>(w.scene->objects.size());
  s.triangles = w.scene->triangle_count();
  // Floor area: the interior recorded by the generator, else the bounds.
  std::ifstream in(folder / "scene.json");
  const auto j = nlohmann::json::parse(in, nullptr, false);
  if (!j.is_discarded() && j.contains("metadata") && j["metadata"].contains("interior_size_m")) {
    const auto& size = j["metadata"]["interior_size_m"];
    s.floor_area = size[0].get<double>() * size[1].get<double>();
    s.split = j["metadata"].value("split", "");
    s.pack = j["metadata"].value("pack", "");
  } else if (!j.is_discarded() && j.contains("metadata") &&
             j["metadata"].value("room_type", "") == scenes::kApartmentType) {
    s.type = scenes::kApartmentType;
    s.floor_area = j["metadata"].value("floor_area_m2", 0.0);
    s.split = j["metadata"].value("split", "");
    s.pack = j["metadata"].value("pack", "");
  } else {
    const Eigen::Vector3f size = w.scene->bounds.sizes();
    s.floor_area = size.x() * size.z();
  }
  // Targets: those of the room type, or an apartment's whole target set
  // (robothor unless its scene.json names another).
  std::vector<std::string> expected;
  if (s.type == scenes::kApartmentType) {
    for (const auto target : w.scene->targets().categories) expected.emplace_back(target);
  } else if (const auto type = parse_room_type(s.type)) {
    for (const auto target : targets_of(*type)) expected.emplace_back(target);
  }
  {
    for (const auto& category : expected) {
      ++s.targets_expected;
      bool present = false;
      for (const auto& o : w.scene->objects) present = present || o.category == category;
      if (!present) {
        s.missing.push_back(category);
        continue;
      }
      ++s.targets_present;
      const auto goal = w.visibility.states_seeing(w.physics, w.graph, category);
      if (std::count(goal.begin(), goal.end(), 1) == 0) s.invisible.push_back(category);
    }
  }
  return s;
}

}  // namespace

Runner add_scene_stats(CLI::App& app) {
  auto* command = app.add_subcommand(
      "scene-stats",
      "Per room type: floor area, reachable positions, objects, targets and triangles of a "
      "generated library, and every target that is missing or not visible from a reachable state");
  auto dir = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  auto rooms = std::make_shared<bool>(false);
  command->add_option("DIR", *dir, "Library folder written by gen-scenes")->required();
  command->add_flag("--json", *json, "Print JSON (every room) instead of tables");
  command->add_flag("--rooms", *rooms, "Also print one line per room");
  return [dir, json, rooms]() {
    std::error_code ec;
    if (!fs::is_directory(*dir, ec)) return fail(*dir + ": not a folder");
    std::vector<fs::path> folders;
    for (const auto& entry : fs::directory_iterator(*dir, ec)) {
      if (entry.is_directory() && entry.path().filename().string()[0] != '.' &&
          fs::exists(entry.path() / "scene.json"))
        folders.push_back(entry.path());
    }
    std::sort(folders.begin(), folders.end());
    if (folders.empty()) return fail(*dir + ": no scene folders (subfolders with a scene.json)");
    std::vector<RoomStats> stats;
    for (const auto& folder : folders) {
      auto s = room_stats(folder);
      if (!s) return fail(s.error().message);
      stats.push_back(std::move(s).value());
    }
    int problems = 0;
    for (const auto& s : stats) problems += static_cast<int>(s.missing.size() + s.invisible.size());
    if (*json) {
      nlohmann::json out = nlohmann::json::array();
      for (const auto& s : stats) {
        out.push_back({{"name", s.name},
                       {"room_type", s.type},
                       {"split", s.split},
                       {"pack", s.pack},
                       {"floor_area_m2", s.floor_area},
                       {"reachable_positions", s.positions},
                       {"objects", s.objects},
                       {"targets_present", s.targets_present},
                       {"targets_expected", s.targets_expected},
                       {"triangles", s.triangles},
                       {"missing_targets", s.missing},
                       {"invisible_targets", s.invisible}});
      }
      std::cout << out.dump(2) << "\n";
      return problems ? 1 : 0;
    }
    std::cout << std::fixed << std::setprecision(1);
    std::cout << std::left << std::setw(13) << "room type" << std::right << std::setw(6) << "rooms"
              << std::setw(20) << "floor m2 (range)" << std::setw(18) << "positions" << std::setw(9)
              << "objects" << std::setw(9) << "targets" << std::setw(20) << "triangles (max)"
              << "\n";
    for (int t = 0; t <= kNumRoomTypes; ++t) {
      const std::string type(t < kNumRoomTypes ? room_type_name(static_cast<RoomType>(t))
                                               : scenes::kApartmentType);
      std::vector<const RoomStats*> of;
      for (const auto& s : stats) {
        if (s.type == type) of.push_back(&s);
      }
      if (of.empty()) continue;
      double area = 0, amin = 1e9, amax = 0, positions = 0, objects = 0, targets = 0, tris = 0;
      std::size_t tmax = 0;
      int pmin = 1 << 30, pmax = 0;
      for (const RoomStats* s : of) {
        area += s->floor_area;
        amin = std::min(amin, s->floor_area);
        amax = std::max(amax, s->floor_area);
        positions += s->positions;
        pmin = std::min(pmin, s->positions);
        pmax = std::max(pmax, s->positions);
        objects += s->objects;
        targets += s->targets_present;
        tris += static_cast<double>(s->triangles);
        tmax = std::max(tmax, s->triangles);
      }
      const double n = static_cast<double>(of.size());
      std::ostringstream area_text, pos_text, tri_text, target_text;
      area_text << std::fixed << std::setprecision(1) << area / n << " (" << amin << "-" << amax
                << ")";
      pos_text << std::fixed << std::setprecision(0) << positions / n << " (" << pmin << "-" << pmax
               << ")";
      tri_text << std::fixed << std::setprecision(0) << tris / n << " (" << tmax << ")";
      target_text << std::fixed << std::setprecision(1) << targets / n << "/"
                  << of.front()->targets_expected;
      std::cout << std::left << std::setw(13) << type << std::right << std::setw(6) << of.size()
                << std::setw(20) << area_text.str() << std::setw(18) << pos_text.str()
                << std::setw(9) << objects / n << std::setw(9) << target_text.str() << std::setw(20)
                << tri_text.str() << "\n";
    }
    if (*rooms) {
      std::cout << "\n";
      for (const auto& s : stats) {
        std::cout << std::left << std::setw(16) << s.name << std::setw(7) << s.split << std::right
                  << std::setw(7) << s.floor_area << " m2" << std::setw(6) << s.positions
                  << " positions" << std::setw(4) << s.objects << " objects" << std::setw(3)
                  << s.targets_present << "/" << s.targets_expected << " targets" << std::setw(7)
                  << s.triangles << " triangles\n";
      }
    }
    for (const auto& s : stats) {
      for (const auto& m : s.missing) std::cout << "missing target: " << s.name << " " << m << "\n";
      for (const auto& v : s.invisible)
        std::cout << "target not visible from any reachable state: " << s.name << " " << v << "\n";
    }
    if (problems == 0) std::cout << "every target present and visible from a reachable state\n";
    return problems ? 1 : 0;
  };
}

}  // namespace datnav::cli
