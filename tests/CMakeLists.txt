# GoogleTest suite: one test file per source file, plus end-to-end tests.
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
include(GoogleTest)

get_filename_component(DATNAV_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" ABSOLUTE)

# Every test executable's main(): GoogleTest's, except that a test of a suite
# whose SetUpTestSuite failed fails instead of being reported as skipped.
add_library(datnav_gtest_main STATIC support/gtest_main.cpp)
target_link_libraries(datnav_gtest_main PUBLIC GTest::gtest PRIVATE datnav_warnings)
add_executable(suite_setup_probe support/suite_setup_probe.cpp)
target_link_libraries(suite_setup_probe PRIVATE datnav_gtest_main)
add_test(NAME gtest_suite_setup_failures_fail
         COMMAND ${CMAKE_COMMAND} -DPROBE=$<TARGET_FILE:suite_setup_probe>
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/support/check_suite_setup.cmake)

# datnav_add_test(NAME SOURCE [LIBS...]): a test executable registered with ctest.
function(datnav_add_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE datnav_warnings datnav_sim datnav_scenes datnav_gtest_main ${ARGN})
  target_compile_definitions(${name} PRIVATE DATNAV_SHARED_DIR="${DATNAV_SHARED_DIR}"
                                             DATNAV_BINARY_DIR="${PROJECT_BINARY_DIR}"
                                             DATNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # tests/support: the fixtures shared by the folders (test_files.h, hand_room.h, ...).
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/support)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

# One folder per library of the simulator (sim/base ... sim/env), as in sim/.
include(base/tests.cmake)
include(assets/tests.cmake)
include(nav/tests.cmake)
include(render/tests.cmake)
include(env/tests.cmake)
datnav_add_test(test_primitive_room scenes/test_primitive_room.cpp)
datnav_add_test(test_sh3d_catalog scenes/test_sh3d_catalog.cpp)
datnav_add_test(test_dat_config agent/test_dat_config.cpp datnav_dat_config)  # no LibTorch
if(DATNAV_WITH_TORCH)
  datnav_add_test(test_torch_info agent/test_torch_info.cpp datnav_dat)
  include(agent/dat_tests.cmake OPTIONAL)
endif()

# datnav submit: scripts run here as Slurm would, and through a real Slurm on
# localhost (skipped, exit 77, where its daemons cannot start).
add_test(NAME cli_submit COMMAND ${CMAKE_COMMAND} -E env DATNAV=$<TARGET_FILE:datnav>
                                 bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_submit.sh)
add_test(NAME cli_submit_slurm COMMAND ${CMAKE_COMMAND} -E env DATNAV=$<TARGET_FILE:datnav>
                                       bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_submit_slurm.sh)
set_tests_properties(cli_submit_slurm PROPERTIES SKIP_RETURN_CODE 77 RUN_SERIAL TRUE TIMEOUT 600)
# End-to-end: the CLI on real files, including every bad-input exit path.
add_test(NAME cli_end_to_end
         COMMAND ${CMAKE_COMMAND} -E env DATNAV=$<TARGET_FILE:datnav> DATNAV_SHARED_DIR=${DATNAV_SHARED_DIR}
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.sh)
add_test(NAME cli_scene_regions COMMAND ${CMAKE_COMMAND} -E env DATNAV=$<TARGET_FILE:datnav> bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_scene_regions.sh)

include(scenes/scenes_tests.cmake OPTIONAL)
include(eval/eval_tests.cmake)
include(pictures/tests.cmake)
include(fuzz/fuzz_tests.cmake)
include(${PROJECT_SOURCE_DIR}/python/tests/python_tests.cmake)  # pytest of the Python module

# Benchmarks (not run by ctest; figures go into the issue notes).
add_executable(bench_sim bench/bench_sim.cpp)
target_link_libraries(bench_sim PRIVATE datnav_warnings datnav_sim datnav_scenes benchmark::benchmark)
include(bench/render_bench.cmake OPTIONAL)
add_executable(bench_runner bench/bench_runner.cpp)
target_link_libraries(bench_runner PRIVATE datnav_warnings datnav_eval datnav_scenes benchmark::benchmark)
add_executable(bench_cache bench/bench_cache.cpp)
target_link_libraries(bench_cache PRIVATE datnav_warnings datnav_sim datnav_scenes benchmark::benchmark)
# datnav_experiments: the tables' rows and the committed records of finished runs.
datnav_add_test(test_tables experiments/test_tables.cpp datnav_experiments datnav_dat_config)
datnav_add_test(test_records experiments/test_records.cpp datnav_experiments ZLIB::ZLIB)
datnav_add_test(test_slurm experiments/test_slurm.cpp datnav_experiments)
if(DATNAV_WITH_TORCH)
  datnav_add_test(test_training_session experiments/test_training_session.cpp datnav_experiments_training)
endif()
