# datnav_sim: scene model, assimp import, Bullet world, motion, navigation grid,
# visibility (and later the EGL renderer and environments).

add_library(datnav_sim
  src/categories.cpp
  src/file_io.cpp
  src/json_checked.cpp
  src/scene.cpp
  src/protocol.cpp
  src/zip_io.cpp
  src/mesh_import.cpp
  src/scene_loader.cpp
  src/physics.cpp
  src/motion.cpp
  src/nav_graph.cpp
  src/visibility.cpp
  src/world.cpp
  src/environment.cpp
)
target_include_directories(datnav_sim PUBLIC include PRIVATE src)
# Eigen (geometry types) and nlohmann-json (json_checked.h) appear in public
# headers; Bullet, assimp and OpenCV are implementation details.
target_link_libraries(datnav_sim
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE datnav_warnings PkgConfig::BULLET assimp::assimp PkgConfig::MINIZIP
          opencv_core opencv_imgproc opencv_imgcodecs)
include(render.cmake OPTIONAL)
# State caches and the cached environment (issue 7): HDF5's C API stays private.
target_sources(datnav_sim PRIVATE src/hdf5_file.cpp src/state_cache.cpp src/cached_environment.cpp
                                  src/offline_export.cpp)
target_link_libraries(datnav_sim PRIVATE PkgConfig::HDF5)
target_compile_definitions(datnav_sim PRIVATE DATNAV_VERSION="${PROJECT_VERSION}")
