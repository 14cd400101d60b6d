// The scene library (what `datnav gen-scenes` writes): rooms of the chosen
// types x floorplans and apartments, generated on worker threads, each
// written as a scene folder under one output folder.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "datnav/base/expected.h"
#include "datnav/base/protocol.h"
#include "datnav/scenes/asset_pack.h"
#include "datnav/scenes/room_generator.h"

namespace datnav::scenes {

struct LibraryTypes {
  std::vector<RoomType> rooms;  // in the order given, each once
  bool apartments = false;
};

// "kitchen,bedroom,apartment": errors name --types.
Expected<LibraryTypes> parse_library_types(const std::string& text);

// "1-30", "3", "1,5,21-25" (sorted, each once); floorplans run from 1 to
// `last`. Errors name --floorplans.
Expected<std::vector<int>> parse_floorplans(const std::string& text, int last);

// The pack `name` names: builtin, sh3d (the archives in `assets`), or auto
// (sh3d when `assets` holds archives, else builtin).
Expected<std::unique_ptr<AssetPack>> open_asset_pack(const std::string& name,
                                                     const std::string& assets);

struct LibraryConfig {
  std::string out;  // output folder (created)
  LibraryTypes types;
  // Floorplans of every type given ("" in the CLI: every one, 1-30 of each
  // room type and 1-89 of apartments).
  std::vector<int> floorplans;
  std::uint64_t seed = 0;
  bool textures = true;
  DoorStyle doors = DoorStyle::Opening;        // single rooms
  WindowStyle windows = WindowStyle::Opening;  // single rooms
  int threads = 0;                             // 0: one per core (at most one per scene)
};

struct LibraryProgress {
  std::size_t done = 0, total = 0;
  std::string last;    // name of the scene written last
  double seconds = 0;  // since the start
};

struct LibraryCallbacks {
  // Once the scenes are counted, before the first is generated.
  std::function<void(std::size_t total)> starting;
  // After each scene written (from a worker, one call at a time).
  std::function<void(const LibraryProgress&)> progress;
};

struct LibrarySummary {
  std::size_t written = 0;
  int threads = 0;
  double seconds = 0;
  std::size_t mean_triangles = 0, max_triangles = 0;  // per scene written
  // Messages of the scenes that failed (the first stops the workers; the
  // others were already under way). Empty when every scene was written.
  std::vector<std::string> errors;
};

// Generates and writes the library with `pack`. Fails (naming the folder)
// when the output folder cannot be created or written; a scene that fails is
// in the summary's errors.
Expected<LibrarySummary> generate_library(AssetPack& pack, const LibraryConfig& config,
                                          const LibraryCallbacks& callbacks = {});

}  // namespace datnav::scenes
