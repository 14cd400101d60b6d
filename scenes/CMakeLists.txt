# datnav_scenes: procedural rooms, asset catalogue, exporter.
find_package(meshoptimizer REQUIRED)
add_library(datnav_scenes src/primitive_room.cpp src/sh3d_catalog.cpp src/asset_pack.cpp src/builtin_geometry.cpp
                          src/room_generator.cpp src/room_placement.cpp src/room_shell.cpp
                          src/room_scripts.cpp src/apartment_generator.cpp
                          src/shell_textures.cpp src/library.cpp)
target_include_directories(datnav_scenes PUBLIC include)
target_link_libraries(datnav_scenes
  PUBLIC datnav_nav
  PRIVATE datnav_warnings assimp::assimp nlohmann_json::nlohmann_json PkgConfig::MINIZIP
          meshoptimizer::meshoptimizer opencv_core opencv_imgproc)
