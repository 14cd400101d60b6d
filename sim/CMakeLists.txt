# datnav_sim: scene model, assimp import, Bullet world, motion, navigation grid,
# visibility (and later the EGL renderer and environments).

# How a mesh file is handed to assimp, shared by datnav_sim's importer and by
# datnav-mesh-check, the program the importer runs to read a file on disk in a
# process of its own first (a hang or crash in assimp ends that process).
add_library(datnav_mesh_read STATIC src/mesh_read.cpp)
target_include_directories(datnav_mesh_read PUBLIC include)
target_link_libraries(datnav_mesh_read PRIVATE datnav_warnings assimp::assimp)
add_executable(datnav-mesh-check src/mesh_check_main.cpp)
target_link_libraries(datnav-mesh-check PRIVATE datnav_warnings datnav_mesh_read assimp::assimp)
# Beside the datnav CLI, where the importer looks first.
set_target_properties(datnav-mesh-check PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
include(GNUInstallDirs)
install(TARGETS datnav-mesh-check RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/datnav)

add_library(datnav_sim
  src/categories.cpp
  src/file_io.cpp
  src/heap.cpp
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
  PRIVATE datnav_warnings datnav_mesh_read PkgConfig::BULLET assimp::assimp PkgConfig::MINIZIP
          opencv_core opencv_imgproc opencv_imgcodecs)
add_dependencies(datnav_sim datnav-mesh-check)  # whatever links datnav_sim can import meshes
target_compile_definitions(datnav_sim PRIVATE
  DATNAV_MESH_CHECK_BUILD_PATH="$<TARGET_FILE:datnav-mesh-check>"
  DATNAV_MESH_CHECK_INSTALL_PATH="${CMAKE_INSTALL_FULL_LIBEXECDIR}/datnav/datnav-mesh-check")
include(render.cmake OPTIONAL)
# State caches and the cached environment (issue 7): HDF5's C API stays private.
target_sources(datnav_sim PRIVATE src/hdf5_file.cpp src/state_cache.cpp src/cached_environment.cpp
                                  src/offline_export.cpp)
target_link_libraries(datnav_sim PRIVATE PkgConfig::HDF5)
target_compile_definitions(datnav_sim PRIVATE DATNAV_VERSION="${PROJECT_VERSION}")
