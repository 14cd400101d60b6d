# datnav_env: the live Environment (World + renderer + detector), the task
# (rewards, success), shortest paths over an environment, state caches and the
# cached environment (issue 7), and the per-scene offline export. HDF5's C API
# and OpenCV stay private.
add_library(datnav_env
  src/environment.cpp
  src/task.cpp
  src/planning.cpp
  src/hdf5_file.cpp
  src/state_cache.cpp
  src/state_cache_writer.cpp
  src/cached_environment.cpp
  src/offline_export.cpp
)
target_include_directories(datnav_env PUBLIC include PRIVATE src)
target_link_libraries(datnav_env
  PUBLIC datnav_render
  PRIVATE datnav_warnings PkgConfig::HDF5 opencv_core opencv_imgproc)
target_compile_definitions(datnav_env PRIVATE DATNAV_VERSION="${PROJECT_VERSION}")
