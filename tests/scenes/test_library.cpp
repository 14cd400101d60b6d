// The scene library (library.h): the --types and --floorplans parsers, the
// pack choice, and a small library generated with 1 and 2 workers.
#include "datnav/scenes/library.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "test_files.h"

namespace datnav::scenes {
namespace {

namespace fs = std::filesystem;

TEST(Library, TypesKeepTheirOrderOnceAndApartmentsApart) {
  auto t = parse_library_types("bedroom,kitchen,bedroom,apartment");
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_EQ(t->rooms, (std::vector<RoomType>{RoomType::Bedroom, RoomType::Kitchen}));
  EXPECT_TRUE(t->apartments);
  auto only = parse_library_types("apartment");
  ASSERT_TRUE(only.ok());
  EXPECT_TRUE(only->rooms.empty());
  auto bad = parse_library_types("kitchen,attic");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message,
            "--types: unknown room type \"attic\" (expected kitchen, living_room, bedroom, "
            "bathroom or apartment)");
  auto none = parse_library_types(",,");
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().message, "--types: no room type given");
}

TEST(Library, FloorplansAreSortedOnceAndInRange) {
  auto f = parse_floorplans("21-23,3,1,22", 30);
  ASSERT_TRUE(f.ok()) << f.error().message;
  EXPECT_EQ(*f, (std::vector<int>{1, 3, 21, 22, 23}));
  auto apartments = parse_floorplans("80-89", 89);
  ASSERT_TRUE(apartments.ok());
  EXPECT_EQ(apartments->size(), 10u);
  for (const auto& [text, message] :
       std::map<std::string, std::string>{{"0-3", "\"0-3\" is out of range (floorplans are 1-30)"},
                                          {"31", "\"31\" is out of range (floorplans are 1-30)"},
                                          {"5-2", "\"5-2\" is out of range (floorplans are 1-30)"},
                                          {"2-a", "\"2-a\" is not a number or a range like 1-30"},
                                          {"-4", "\"-4\" is not a number or a range like 1-30"},
                                          {",", "no floorplan given"}}) {
    auto bad = parse_floorplans(text, 30);
    ASSERT_FALSE(bad.ok()) << text;
    EXPECT_EQ(bad.error().message, "--floorplans: " + message);
  }
}

TEST(Library, TheAutoPackIsBuiltinWithoutArchives) {
  const fs::path empty = fs::temp_directory_path() / ("datnav_no_sh3d_" + std::to_string(getpid()));
  fs::create_directories(empty);
  auto pack = open_asset_pack("auto", empty.string());
  ASSERT_TRUE(pack.ok()) << pack.error().message;
  EXPECT_EQ((*pack)->name(), "builtin");
  auto builtin = open_asset_pack("builtin", "/nonexistent");
  ASSERT_TRUE(builtin.ok());
  EXPECT_EQ((*builtin)->name(), "builtin");
  auto sh3d = open_asset_pack("sh3d", empty.string());
  ASSERT_FALSE(sh3d.ok());
  EXPECT_NE(sh3d.error().message.find(empty.string()), std::string::npos);
  fs::remove_all(empty);
}

// Every file of a folder, by relative path.
std::map<std::string, std::string> tree(const fs::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_regular_file())
      files[fs::relative(e.path(), root).string()] = testing::file_text(e.path());
  }
  return files;
}

TEST(Library, TwoWorkersWriteTheLibraryOneWorkerWrites) {
  const fs::path dir = fs::temp_directory_path() / ("datnav_library_" + std::to_string(getpid()));
  fs::remove_all(dir);
  auto pack = open_asset_pack("builtin", "");
  ASSERT_TRUE(pack.ok());
  LibraryConfig config;
  config.types.rooms = {RoomType::Bathroom, RoomType::Bedroom};
  config.floorplans = {2, 21};
  config.seed = 5;
  std::map<int, std::map<std::string, std::string>> written;
  for (int threads : {1, 2}) {
    config.out = (dir / std::to_string(threads)).string();
    config.threads = threads;
    std::size_t announced = 0;
    std::vector<std::size_t> done;
    LibraryCallbacks callbacks;
    callbacks.starting = [&](std::size_t total) { announced = total; };
    callbacks.progress = [&](const LibraryProgress& p) {
      EXPECT_EQ(p.total, 4u);
      EXPECT_FALSE(p.last.empty());
      done.push_back(p.done);
    };
    auto summary = generate_library(**pack, config, callbacks);
    ASSERT_TRUE(summary.ok()) << summary.error().message;
    EXPECT_TRUE(summary->errors.empty());
    EXPECT_EQ(summary->written, 4u);
    EXPECT_EQ(summary->threads, threads);
    EXPECT_GT(summary->mean_triangles, 0u);
    EXPECT_GE(summary->max_triangles, summary->mean_triangles);
    EXPECT_EQ(announced, 4u);
    EXPECT_EQ(done, (std::vector<std::size_t>{1, 2, 3, 4}));
    for (const char* room : {"bathroom_02", "bathroom_21", "bedroom_02", "bedroom_21"})
      EXPECT_TRUE(fs::exists(fs::path(config.out) / room / "scene.json")) << room;
    written[threads] = tree(config.out);
  }
  EXPECT_GT(written[1].size(), 8u);
  EXPECT_EQ(written[1], written[2]);
  fs::remove_all(dir);
}

TEST(Library, AnOutputFolderThatCannotBeMadeIsRefusedByName) {
  auto pack = open_asset_pack("builtin", "");
  ASSERT_TRUE(pack.ok());
  LibraryConfig config;
  config.out = "/proc/datnav-library";
  config.types.rooms = {RoomType::Kitchen};
  config.floorplans = {1};
  auto refused = generate_library(**pack, config);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(
      refused.error().message.rfind("/proc/datnav-library: cannot create the output folder", 0), 0u)
      << refused.error().message;
}

}  // namespace
}  // namespace datnav::scenes
