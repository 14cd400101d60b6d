# DATNAV_BUILD_FUZZ=ON: libFuzzer harnesses fuzz_NAME (clang only). Included
# from the top-level CMakeLists.txt before the libraries, so that every
# library is built with coverage instrumentation and AddressSanitizer.
# tools/fuzz.sh configures build-fuzz/ this way and runs each harness.
include(${CMAKE_CURRENT_LIST_DIR}/harnesses.cmake)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "DATNAV_BUILD_FUZZ needs clang (libFuzzer): configure with "
                      "-DCMAKE_CXX_COMPILER=clang++ (tools/fuzz.sh does)")
endif()
add_compile_options(-fsanitize=fuzzer-no-link,address -fno-omit-frame-pointer)
add_link_options(-fsanitize=address)
foreach(harness IN LISTS DATNAV_FUZZ_HARNESSES)
  add_executable(fuzz_${harness} ${DATNAV_FUZZ_DIR}/fuzz_${harness}.cpp)
  datnav_fuzz_libs(${harness} libs)
  target_link_libraries(fuzz_${harness} PRIVATE datnav_warnings ${libs})
  target_link_options(fuzz_${harness} PRIVATE -fsanitize=fuzzer)
endforeach()
