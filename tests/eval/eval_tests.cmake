datnav_add_test(test_agent agent/test_agent.cpp datnav_agent)
datnav_add_test(test_environment sim/test_environment.cpp)
datnav_add_test(test_episodes eval/test_episodes.cpp datnav_eval)
datnav_add_test(test_runner eval/test_runner.cpp datnav_eval)
datnav_add_test(test_metrics eval/test_metrics.cpp datnav_eval)
# Independent Python implementation of the metric formulas (standard library only).
add_test(NAME metrics_independent_python
         COMMAND ${CMAKE_COMMAND} -E env DATNAV=$<TARGET_FILE:datnav>
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/eval/check_metrics.sh ${CMAKE_CURRENT_SOURCE_DIR}/eval)
