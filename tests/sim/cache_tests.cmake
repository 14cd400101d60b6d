# State cache, cached environment and offline export (issue 7); included from
# tests/CMakeLists.txt, which defines datnav_add_test().
set(DATNAV_CACHE_TEST_DIR ${CMAKE_CURRENT_LIST_DIR})
foreach(name test_state_cache test_cached_environment test_offline_export)
  datnav_add_test(${name} ${DATNAV_CACHE_TEST_DIR}/${name}.cpp)
  target_include_directories(${name} PRIVATE ${DATNAV_CACHE_TEST_DIR})
endforeach()
