# datnav_env's tests: the environment, the task, planning, the state cache,
# the cached environment and the offline export (issue 7); included from
# tests/CMakeLists.txt, which defines datnav_add_test().
set(DATNAV_CACHE_TEST_DIR ${CMAKE_CURRENT_LIST_DIR})
foreach(name test_environment test_planning test_task)
  datnav_add_test(${name} ${DATNAV_CACHE_TEST_DIR}/${name}.cpp)
endforeach()
foreach(name test_state_cache test_cached_environment test_offline_export)
  datnav_add_test(${name} ${DATNAV_CACHE_TEST_DIR}/${name}.cpp)
endforeach()
# The HDF5 layer the cache writes through (internal to datnav_env).
datnav_add_test(test_hdf5_file ${DATNAV_CACHE_TEST_DIR}/test_hdf5_file.cpp)
target_include_directories(test_hdf5_file PRIVATE ${PROJECT_SOURCE_DIR}/sim/env/src)
target_link_libraries(test_hdf5_file PRIVATE PkgConfig::HDF5)
