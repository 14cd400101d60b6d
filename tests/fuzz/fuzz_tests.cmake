# Regression runners of the fuzz harnesses (normal build, any compiler): each
# harness with regress_main.cpp instead of libFuzzer, run by ctest on its seed
# corpus and on every crash input kept for it.
include(${CMAKE_CURRENT_LIST_DIR}/harnesses.cmake)
foreach(harness IN LISTS DATNAV_FUZZ_HARNESSES)
  add_executable(fuzz_regress_${harness} ${DATNAV_FUZZ_DIR}/fuzz_${harness}.cpp
                                         ${DATNAV_FUZZ_DIR}/regress_main.cpp)
  datnav_fuzz_libs(${harness} libs)
  target_link_libraries(fuzz_regress_${harness} PRIVATE datnav_warnings ${libs})
  target_compile_definitions(fuzz_regress_${harness} PRIVATE DATNAV_FUZZ_REGRESSION)
  add_test(NAME fuzz_corpus_${harness}
           COMMAND fuzz_regress_${harness} ${DATNAV_FUZZ_DIR}/corpus/${harness}
                   ${DATNAV_FUZZ_DIR}/crashes/${harness})
  set_tests_properties(fuzz_corpus_${harness} PROPERTIES TIMEOUT 300)
endforeach()
