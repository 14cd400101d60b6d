# DAT model family tests (issue 6); included from tests/CMakeLists.txt when
# DATNAV_WITH_TORCH is on. Only test_dat_modules includes torch (it reaches the
# library's internal modules); the others use the torch-free façade.
datnav_add_test(test_dat_tomg agent/test_dat_tomg.cpp datnav_dat)
datnav_add_test(test_dat_model agent/test_dat_model.cpp datnav_dat)
datnav_add_test(test_dat_image_features agent/test_dat_image_features.cpp datnav_dat)
datnav_add_test(test_dat_agent agent/test_dat_agent.cpp datnav_dat)
datnav_add_test(test_dat_updates agent/test_dat_updates.cpp datnav_dat)
datnav_add_test(test_dat_training agent/test_dat_training.cpp datnav_dat)
datnav_add_test(test_dat_modules agent/test_dat_modules.cpp datnav_dat)
datnav_add_test(test_dat_batched_matmul agent/test_dat_batched_matmul.cpp datnav_dat)
datnav_add_test(test_dat_row_gather agent/test_dat_row_gather.cpp datnav_dat)
datnav_add_test(test_dat_softmax agent/test_dat_softmax.cpp datnav_dat)
datnav_add_test(test_dat_image_encoder agent/test_dat_image_encoder.cpp datnav_dat)
datnav_add_test(test_dat_torchscript_agent agent/test_dat_torchscript_agent.cpp datnav_dat)
datnav_add_test(test_dat_encoder_training agent/test_dat_encoder_training.cpp datnav_dat)
datnav_add_test(test_dat_blas agent/test_dat_blas.cpp datnav_dat)
datnav_add_test(test_dat_learned_detector agent/test_dat_learned_detector.cpp datnav_dat)
datnav_add_test(test_dat_conv_stack agent/test_dat_conv_stack.cpp datnav_dat)
# The same tests under each of Debian's OpenBLAS builds that are installed,
# whichever the libblas.so.3 alternative points at: the sequential one (no
# locking: datnav serialises LibTorch forwards) and the pthreads one.
foreach(variant sequential pthreads)
  set(dir /usr/lib/x86_64-linux-gnu/openblas-serial)
  if(variant STREQUAL "pthreads")
    set(dir /usr/lib/x86_64-linux-gnu/openblas-pthread)
  endif()
  if(EXISTS ${dir}/libopenblas.so.0)
    add_test(NAME test_dat_blas_openblas_${variant} COMMAND test_dat_blas)
    set_tests_properties(test_dat_blas_openblas_${variant} PROPERTIES
                         ENVIRONMENT "LD_LIBRARY_PATH=${dir};DATNAV_EXPECT_BLAS=${variant}" TIMEOUT 600)
  endif()
endforeach()
# The golden logits under each of OpenBLAS's x86-64 kernel sets this CPU can
# run (OPENBLAS_CORETYPE): their sums differ in the last bits, and the model
# must keep the stated tolerance under every one (skipped, 77, where the CPU or
# the BLAS cannot run that set).
foreach(core Haswell SkylakeX Cooperlake)
  add_test(NAME test_dat_golden_openblas_${core}
           COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/golden_under_blas_core.sh
                   $<TARGET_FILE:test_dat_modules> ${core})
  set_tests_properties(test_dat_golden_openblas_${core} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endforeach()
find_package(Torch REQUIRED QUIET)  # its targets are scoped to agent/; find them here too
target_include_directories(test_dat_modules PRIVATE ${PROJECT_SOURCE_DIR}/agent/dat/src)
target_include_directories(test_dat_batched_matmul PRIVATE ${PROJECT_SOURCE_DIR}/agent/dat/src)
target_link_libraries(test_dat_batched_matmul PRIVATE ${TORCH_LIBRARIES})
target_compile_options(test_dat_batched_matmul PRIVATE ${TORCH_CXX_FLAGS})
target_include_directories(test_dat_row_gather PRIVATE ${PROJECT_SOURCE_DIR}/agent/dat/src)
target_include_directories(test_dat_softmax PRIVATE ${PROJECT_SOURCE_DIR}/agent/dat/src)
target_link_libraries(test_dat_softmax PRIVATE ${TORCH_LIBRARIES})
target_compile_options(test_dat_softmax PRIVATE ${TORCH_CXX_FLAGS})
target_link_libraries(test_dat_row_gather PRIVATE ${TORCH_LIBRARIES})
target_compile_options(test_dat_row_gather PRIVATE ${TORCH_CXX_FLAGS})
target_include_directories(test_dat_learned_detector PRIVATE ${PROJECT_SOURCE_DIR}/agent/dat/src)
target_include_directories(test_dat_image_encoder PRIVATE ${PROJECT_SOURCE_DIR}/agent/dat/src)
target_link_libraries(test_dat_image_encoder PRIVATE ${TORCH_LIBRARIES})
target_compile_options(test_dat_image_encoder PRIVATE ${TORCH_CXX_FLAGS})
target_include_directories(test_dat_conv_stack PRIVATE ${PROJECT_SOURCE_DIR}/agent/dat/src)
target_link_libraries(test_dat_conv_stack PRIVATE ${TORCH_LIBRARIES})
target_compile_options(test_dat_conv_stack PRIVATE ${TORCH_CXX_FLAGS})
target_link_libraries(test_dat_modules PRIVATE ${TORCH_LIBRARIES})
target_compile_options(test_dat_modules PRIVATE ${TORCH_CXX_FLAGS})
target_link_libraries(test_dat_learned_detector PRIVATE ${TORCH_LIBRARIES})
target_compile_options(test_dat_learned_detector PRIVATE ${TORCH_CXX_FLAGS})

# Forward time per step for both presets (not run by ctest): build/tests/bench_dat
add_executable(bench_dat ${CMAKE_CURRENT_LIST_DIR}/../bench/bench_dat.cpp)
target_link_libraries(bench_dat PRIVATE datnav_warnings datnav_dat benchmark::benchmark)
# The detector's and the encoder's time per frame on each convolution path
# (not run by ctest): build/tests/bench_perception
add_executable(bench_perception ${CMAKE_CURRENT_LIST_DIR}/../bench/bench_perception.cpp)
target_include_directories(bench_perception PRIVATE ${PROJECT_SOURCE_DIR}/agent/dat/src)
target_compile_definitions(bench_perception PRIVATE DATNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(bench_perception PRIVATE ${TORCH_CXX_FLAGS})
target_link_libraries(bench_perception PRIVATE datnav_warnings datnav_dat benchmark::benchmark
                                               ${TORCH_LIBRARIES})

# The end-to-end runs below train real models: 15 minutes at most, three times
# that in the sanitizer build (train_cli_end_to_end took 712 s under ASan with
# untextured rooms and ran past 900 s with textured ones while CI shared the cores).
set(DATNAV_E2E_TIMEOUT 900)
if(DATNAV_SANITIZE)
  set(DATNAV_E2E_TIMEOUT 2700)
endif()

# datnav train end to end: loss falls, the trained agent beats random, Ctrl-C / resume.
add_test(NAME train_cli_end_to_end
         COMMAND ${CMAKE_COMMAND} -E env DATNAV=$<TARGET_FILE:datnav>
                 bash ${CMAKE_CURRENT_LIST_DIR}/test_train_cli.sh)
set_tests_properties(train_cli_end_to_end PROPERTIES TIMEOUT ${DATNAV_E2E_TIMEOUT})

# datnav reproduce end to end on a tiny budget (stages, selection on val, table, kill + rerun).
add_test(NAME reproduce_end_to_end
         COMMAND ${CMAKE_COMMAND} -E env DATNAV=$<TARGET_FILE:datnav>
                 bash ${PROJECT_SOURCE_DIR}/tests/cli/test_reproduce.sh)
set_tests_properties(reproduce_end_to_end PROPERTIES TIMEOUT ${DATNAV_E2E_TIMEOUT})
# datnav submit reproduce: preparation, array tasks and merge run as Slurm would.
add_test(NAME cli_submit_reproduce
         COMMAND ${CMAKE_COMMAND} -E env DATNAV=$<TARGET_FILE:datnav>
                 bash ${PROJECT_SOURCE_DIR}/tests/cli/test_submit_reproduce.sh)
set_tests_properties(cli_submit_reproduce PROPERTIES TIMEOUT ${DATNAV_E2E_TIMEOUT})
# The same through a real Slurm on localhost (skipped, exit 77, where its
# daemons cannot start).
add_test(NAME cli_submit_slurm_reproduce
         COMMAND ${CMAKE_COMMAND} -E env DATNAV=$<TARGET_FILE:datnav>
                 bash ${PROJECT_SOURCE_DIR}/tests/cli/test_submit_slurm_reproduce.sh)
set_tests_properties(cli_submit_slurm_reproduce PROPERTIES SKIP_RETURN_CODE 77 RUN_SERIAL TRUE
                                                           TIMEOUT ${DATNAV_E2E_TIMEOUT})

# The shipped checkpoints load and beat random live on test rooms.
add_test(NAME shipped_models_beat_random
         COMMAND ${CMAKE_COMMAND} -E env DATNAV=$<TARGET_FILE:datnav>
                 MODELS=${PROJECT_SOURCE_DIR}/models
                 bash ${PROJECT_SOURCE_DIR}/tests/cli/test_shipped_models.sh)
set_tests_properties(shipped_models_beat_random PROPERTIES TIMEOUT ${DATNAV_E2E_TIMEOUT})

# The target set on apartments: RoboTHOR's 13 in scene-info, episodes, training
# and evaluation; a 22-category model, a mixed train split and an export refused.
add_test(NAME cli_apartment_targets
         COMMAND ${CMAKE_COMMAND} -E env DATNAV=$<TARGET_FILE:datnav>
                 MODELS=${PROJECT_SOURCE_DIR}/models
                 bash ${PROJECT_SOURCE_DIR}/tests/cli/test_apartment_targets.sh)
set_tests_properties(cli_apartment_targets PROPERTIES TIMEOUT ${DATNAV_E2E_TIMEOUT})

# --detector and --sample end to end, train-detector and eval-detector (issue 24).
add_test(NAME cli_detector
         COMMAND ${CMAKE_COMMAND} -E env DATNAV=$<TARGET_FILE:datnav> MODELS=${PROJECT_SOURCE_DIR}/models
                 bash ${PROJECT_SOURCE_DIR}/tests/cli/test_detector.sh)
set_tests_properties(cli_detector PROPERTIES TIMEOUT 600)
