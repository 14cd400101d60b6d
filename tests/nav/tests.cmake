# datnav_nav's tests; included from tests/CMakeLists.txt.
datnav_add_test(test_physics nav/test_physics.cpp)
datnav_add_test(test_motion nav/test_motion.cpp)
datnav_add_test(test_nav_graph nav/test_nav_graph.cpp)
datnav_add_test(test_visibility nav/test_visibility.cpp)
datnav_add_test(test_world nav/test_world.cpp)
