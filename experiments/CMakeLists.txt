# datnav_experiments: the paper's experiments above eval and agent: the tables'
# rows and budgets, and the committed records of finished runs (results/).
add_library(datnav_experiments src/tables.cpp)
target_include_directories(datnav_experiments PUBLIC include)
target_link_libraries(datnav_experiments PRIVATE datnav_warnings)
