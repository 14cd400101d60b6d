cmake_minimum_required(VERSION 3.20)
project(datnav VERSION 0.1.0 LANGUAGES CXX)

option(DATNAV_BUILD_TESTS "Build the GoogleTest suite and benchmarks" ON)
option(DATNAV_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DATNAV_WITH_TORCH "Build datnav_dat (the DAT agent family) against LibTorch" ON)
option(DATNAV_BUILD_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang; tools/fuzz.sh)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# Warnings apply to our own targets only (not to third-party headers).
add_library(datnav_warnings INTERFACE)
target_compile_options(datnav_warnings INTERFACE -Wall -Wextra)
if(DATNAV_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet)
pkg_check_modules(MINIZIP REQUIRED IMPORTED_TARGET minizip)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5)  # C API, state caches (sim/env/src/hdf5_file.*)
find_package(assimp REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
# Image and video files (imgcodecs, videoio) are read and written only by the
# codec module that datnav_sim loads at run time (sim/CMakeLists.txt).
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)

if(DATNAV_BUILD_FUZZ)
  include(tests/fuzz/libfuzzer.cmake)
endif()

add_subdirectory(sim)
add_subdirectory(scenes)
add_subdirectory(agent)
add_subdirectory(eval)
add_subdirectory(pictures)  # trajectory figures and episode videos
add_subdirectory(experiments)  # the paper's tables as experiments: rows, budgets, records
add_subdirectory(tools)
add_subdirectory(python)  # the datnav Python module (pybind11; docs/python.md)

if(DATNAV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
