# datnav_experiments: the paper's experiments above eval and agent: the tables'
# rows and budgets, and the committed records of finished runs (results/).
add_library(datnav_experiments src/tables.cpp src/records.cpp)
target_include_directories(datnav_experiments PUBLIC include)
target_link_libraries(datnav_experiments
  PUBLIC datnav_sim nlohmann_json::nlohmann_json
  PRIVATE datnav_warnings datnav_eval ZLIB::ZLIB)
