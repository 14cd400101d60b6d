# The pybind11 module `datnav` (docs/python.md): a thin binding over
# datnav_env, datnav_agent and datnav_eval. Built into build/python
# (PYTHONPATH=build/python) and installed by `cmake --install` into
# DATNAV_PYTHON_INSTALL_DIR.
#
# Debian's interpreter is the one pybind11-dev, python3-numpy and python3-pytest
# belong to; it is preferred over whatever `python3` is first on PATH.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 CONFIG REQUIRED)
# For python/tests/python_tests.cmake (included from tests/, another directory scope).
set(DATNAV_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} CACHE INTERNAL "interpreter of the datnav module")

# The static libraries the module links go into a shared object.
set_target_properties(datnav_base datnav_assets datnav_nav datnav_render datnav_env datnav_mesh_read datnav_agent datnav_eval PROPERTIES POSITION_INDEPENDENT_CODE ON)

pybind11_add_module(datnav_python MODULE src/module.cpp src/core.cpp src/env.cpp src/vector_env.cpp
                                         src/evaluate.cpp)
set_target_properties(datnav_python PROPERTIES OUTPUT_NAME datnav
                                               LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_compile_features(datnav_python PRIVATE cxx_std_20)
target_link_libraries(datnav_python PRIVATE datnav_warnings datnav_eval datnav_agent datnav_env
                                            nlohmann_json::nlohmann_json Threads::Threads)
# With LibTorch: learned detectors (detector="learned:FILE") and dat: agents in
# the module, as in the CLI (docs/detector.md); datnav_dat stays the only
# library that includes LibTorch.
if(DATNAV_WITH_TORCH)
  set_target_properties(datnav_dat datnav_dat_config PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(datnav_python PRIVATE datnav_dat)
  target_compile_definitions(datnav_python PRIVATE DATNAV_PYTHON_HAVE_TORCH=1)
endif()

set(DATNAV_PYTHON_INSTALL_DIR lib/python3/dist-packages
    CACHE STRING "Where cmake --install puts the datnav Python module (relative to the prefix)")
install(TARGETS datnav_python LIBRARY DESTINATION ${DATNAV_PYTHON_INSTALL_DIR})

if(DATNAV_BUILD_TESTS)
  # The same episode driven by C++ directly (no Python), for the pytest
  # comparison of observations and truth.
  add_executable(datnav_env_reference tests/env_reference.cpp)
  target_compile_features(datnav_env_reference PRIVATE cxx_std_20)
  target_link_libraries(datnav_env_reference PRIVATE datnav_warnings datnav_eval datnav_env)
  # The Env.step loop of bench/bench_env.py in C++ (steps per second).
  add_executable(bench_env_cpp bench/bench_env.cpp)
  target_compile_features(bench_env_cpp PRIVATE cxx_std_20)
  target_link_libraries(bench_env_cpp PRIVATE datnav_warnings datnav_eval datnav_env)
endif()
