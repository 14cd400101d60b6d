# datnav_base: what every other library of datnav stands on. No simulator
# concepts; nlohmann-json appears in json_checked.h.

# datnav's codec module (issue 13): image and video files through OpenCV's
# imgcodecs and videoio, which pull in about 230 shared libraries (GDAL,
# FFmpeg, ...: 300 ms of every start-up when linked). datnav_base opens it with
# dlopen the first time a picture or a video is encoded or decoded
# (src/io/image_codec.cpp), found as datnav-mesh-check is (helper_files.h).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
add_library(datnav_codec MODULE src/io/codec_module.cpp)
target_link_libraries(datnav_codec PRIVATE datnav_warnings opencv_core opencv_imgproc
                                           opencv_imgcodecs opencv_videoio)
set_target_properties(datnav_codec PROPERTIES CXX_VISIBILITY_PRESET hidden
                                              VISIBILITY_INLINES_HIDDEN ON
                                              LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
include(GNUInstallDirs)
install(TARGETS datnav_codec LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/datnav)

add_library(datnav_base
  src/categories.cpp
  src/file_io.cpp
  src/heap.cpp
  src/json_checked.cpp
  src/protocol.cpp
  src/worker_pool.cpp
  src/helper_files.cpp
  src/io/image_codec.cpp
)
target_include_directories(datnav_base PUBLIC include PRIVATE src/io)
target_link_libraries(datnav_base
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE datnav_warnings ${CMAKE_DL_LIBS} Threads::Threads)
# Whatever links datnav_base can read and write pictures.
add_dependencies(datnav_base datnav_codec)
target_compile_definitions(datnav_base PRIVATE
  DATNAV_CODEC_FILE_NAME="$<TARGET_FILE_NAME:datnav_codec>"
  DATNAV_CODEC_BUILD_PATH="$<TARGET_FILE:datnav_codec>"
  DATNAV_CODEC_INSTALL_PATH="${CMAKE_INSTALL_FULL_LIBDIR}/datnav/$<TARGET_FILE_NAME:datnav_codec>"
  # Shipped models (find_model_file): the source tree's models/.
  DATNAV_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
