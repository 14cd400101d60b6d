# The Python module's tests (pytest, Debian's python3-pytest), run by ctest;
# included from tests/CMakeLists.txt.
add_test(NAME python_module
         COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=$<TARGET_FILE_DIR:datnav_python>
                 DATNAV=$<TARGET_FILE:datnav>
                 DATNAV_ENV_REFERENCE=$<TARGET_FILE:datnav_env_reference>
                 LP_NUM_THREADS=1 DATNAV_SHARED_DIR=${DATNAV_SHARED_DIR}
                 ${DATNAV_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
                 ${CMAKE_CURRENT_LIST_DIR})
set_tests_properties(python_module PROPERTIES TIMEOUT 900)
