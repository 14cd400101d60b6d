# datnav_eval: episodes, runner, metrics, the offline export, detector evaluation.
add_library(datnav_eval src/episodes.cpp src/runner.cpp src/metrics.cpp src/offline.cpp
                        src/detector_eval.cpp)
target_include_directories(datnav_eval PUBLIC include)
target_link_libraries(datnav_eval
  PUBLIC datnav_env datnav_agent
  PRIVATE datnav_warnings nlohmann_json::nlohmann_json ZLIB::ZLIB Threads::Threads
          opencv_core opencv_imgproc)  # files through datnav_base's codec module
