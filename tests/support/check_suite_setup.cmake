# cmake -DPROBE=<suite_setup_probe> -P check_suite_setup.cmake
# ctest's GoogleTest discovery counts a test as skipped when its output has
# "[  SKIPPED ]" in it, whatever its exit status. A test of a suite whose set-up
# failed must exit non-zero without that text; a GTEST_SKIP() must keep it.
set(skip_pattern "\\[  SKIPPED \\]")
execute_process(COMMAND ${PROBE} --gtest_filter=BrokenSetUp.Test
                RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(code EQUAL 0)
  message(FATAL_ERROR "a test whose suite set-up failed exited 0:\n${out}${err}")
endif()
if("${out}${err}" MATCHES "${skip_pattern}")
  message(FATAL_ERROR "a test whose suite set-up failed says it was skipped:\n${out}${err}")
endif()
if(NOT "${out}${err}" MATCHES "the set-up of test suite BrokenSetUp failed")
  message(FATAL_ERROR "no message about the failed set-up:\n${out}${err}")
endif()
execute_process(COMMAND ${PROBE} --gtest_filter=Skipping.Test
                RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT code EQUAL 0 OR NOT "${out}${err}" MATCHES "${skip_pattern}")
  message(FATAL_ERROR "GTEST_SKIP() no longer skips (exit ${code}):\n${out}${err}")
endif()
