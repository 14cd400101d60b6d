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

# datnav's codec module (issue 13): image and video files through OpenCV's
# imgcodecs and videoio, which pull in about 230 shared libraries (GDAL,
# FFmpeg, ...: 300 ms of every start-up when linked). datnav_sim opens it with
# dlopen the first time a picture or a video is encoded or decoded
# (src/image_codec.cpp), found as datnav-mesh-check is (src/helper_files.h).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
add_library(datnav_codec MODULE src/codec_module.cpp)
target_link_libraries(datnav_codec PRIVATE datnav_warnings opencv_core opencv_imgproc
                                           opencv_imgcodecs opencv_videoio)
set_target_properties(datnav_codec PROPERTIES CXX_VISIBILITY_PRESET hidden
                                              VISIBILITY_INLINES_HIDDEN ON
                                              LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
install(TARGETS datnav_codec LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/datnav)

add_library(datnav_sim
  src/categories.cpp
  src/file_io.cpp
  src/heap.cpp
  src/json_checked.cpp
  src/scene.cpp
  src/protocol.cpp
  src/zip_io.cpp
  src/helper_files.cpp
  src/image_codec.cpp
  src/mesh_import.cpp
  src/scene_loader.cpp
  src/physics.cpp
  src/motion.cpp
  src/nav_graph.cpp
  src/visibility.cpp
  src/world.cpp
  src/environment.cpp
  src/planning.cpp
  src/task.cpp
  src/worker_pool.cpp
)
target_include_directories(datnav_sim PUBLIC include PRIVATE src)
# Eigen (geometry types) and nlohmann-json (json_checked.h) appear in public
# headers; Bullet, assimp and OpenCV are implementation details (image and
# video files go through datnav_codec, loaded at run time).
target_link_libraries(datnav_sim
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE datnav_warnings datnav_mesh_read PkgConfig::BULLET assimp::assimp PkgConfig::MINIZIP
          opencv_core opencv_imgproc ${CMAKE_DL_LIBS})
# Whatever links datnav_sim can import meshes and read and write pictures.
add_dependencies(datnav_sim datnav-mesh-check datnav_codec)
target_compile_definitions(datnav_sim PRIVATE
  DATNAV_MESH_CHECK_BUILD_PATH="$<TARGET_FILE:datnav-mesh-check>"
  DATNAV_MESH_CHECK_INSTALL_PATH="${CMAKE_INSTALL_FULL_LIBEXECDIR}/datnav/datnav-mesh-check"
  DATNAV_CODEC_FILE_NAME="$<TARGET_FILE_NAME:datnav_codec>"
  DATNAV_CODEC_BUILD_PATH="$<TARGET_FILE:datnav_codec>"
  DATNAV_CODEC_INSTALL_PATH="${CMAKE_INSTALL_FULL_LIBDIR}/datnav/$<TARGET_FILE_NAME:datnav_codec>")
include(render.cmake OPTIONAL)
# State caches and the cached environment (issue 7): HDF5's C API stays private.
target_sources(datnav_sim PRIVATE src/hdf5_file.cpp src/state_cache.cpp src/cached_environment.cpp
                                  src/offline_export.cpp)
target_link_libraries(datnav_sim PRIVATE PkgConfig::HDF5)
target_compile_definitions(datnav_sim PRIVATE DATNAV_VERSION="${PROJECT_VERSION}")
# Shipped models (find_model_file): the source tree's models/.
target_compile_definitions(datnav_sim PRIVATE DATNAV_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
