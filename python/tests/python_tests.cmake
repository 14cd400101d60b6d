# The Python module's tests (pytest, Debian's python3-pytest), run by ctest;
# included from tests/CMakeLists.txt.
# In a sanitizer build the module needs the sanitizer runtimes loaded before
# the (uninstrumented) interpreter starts.
set(DATNAV_PYTHON_PRELOAD "")
if(DATNAV_SANITIZE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                  OUTPUT_VARIABLE asan_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libubsan.so
                  OUTPUT_VARIABLE ubsan_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
  # CPython's own objects left at exit are suppressed in its processes only.
  set(DATNAV_PYTHON_PRELOAD
      "LD_PRELOAD=${asan_runtime}:${ubsan_runtime}"
      "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tools/lsan-python.supp:print_suppressions=0")
endif()
add_test(NAME python_module
         COMMAND ${CMAKE_COMMAND} -E env ${DATNAV_PYTHON_PRELOAD}
                 PYTHONPATH=$<TARGET_FILE_DIR:datnav_python>
                 DATNAV=$<TARGET_FILE:datnav>
                 DATNAV_ENV_REFERENCE=$<TARGET_FILE:datnav_env_reference>
                 LP_NUM_THREADS=1 DATNAV_SHARED_DIR=${DATNAV_SHARED_DIR}
                 ${DATNAV_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
                 ${CMAKE_CURRENT_LIST_DIR})
set_tests_properties(python_module PROPERTIES TIMEOUT 900)
