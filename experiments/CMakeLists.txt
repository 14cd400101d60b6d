# datnav_experiments: the paper's experiments above eval and agent: the tables'
# rows and budgets, the committed records of finished runs (results/), and
# the reproduction of a table as a plan of datnav commands (reproduce.h), and
# the Slurm job arrays of a command (slurm.h).
add_library(datnav_experiments src/tables.cpp src/records.cpp src/reproduce.cpp src/reproduce_plan.cpp
                               src/slurm.cpp)
target_include_directories(datnav_experiments PUBLIC include)
target_link_libraries(datnav_experiments
  PUBLIC datnav_env nlohmann_json::nlohmann_json
  PRIVATE datnav_warnings datnav_eval datnav_dat_config ZLIB::ZLIB)
# The manifest records the version of the datnav that made it.
target_compile_definitions(datnav_experiments PRIVATE DATNAV_VERSION="${PROJECT_VERSION}")

# datnav_experiments_training: the training session of `datnav train`
# (training_session.h): LibTorch builds only, since it runs datnav_dat's trainer.
if(DATNAV_WITH_TORCH)
  add_library(datnav_experiments_training src/training_session.cpp)
  target_include_directories(datnav_experiments_training PUBLIC include)
  target_link_libraries(datnav_experiments_training PUBLIC datnav_dat PRIVATE datnav_warnings datnav_eval)
endif()
