# datnav_eval: episodes, runner, metrics, tables.
add_library(datnav_eval src/episodes.cpp src/runner.cpp src/metrics.cpp src/offline.cpp)
target_include_directories(datnav_eval PUBLIC include)
target_link_libraries(datnav_eval
  PUBLIC datnav_sim datnav_agent
  PRIVATE datnav_warnings nlohmann_json::nlohmann_json ZLIB::ZLIB Threads::Threads)
