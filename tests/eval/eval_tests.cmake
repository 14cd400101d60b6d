datnav_add_test(test_agent agent/test_agent.cpp datnav_agent)
datnav_add_test(test_episodes eval/test_episodes.cpp datnav_eval)
datnav_add_test(test_runner eval/test_runner.cpp datnav_eval)
datnav_add_test(test_metrics eval/test_metrics.cpp datnav_eval)
# Independent Python implementation of the metric formulas (standard library only).
add_test(NAME metrics_independent_python
         COMMAND ${CMAKE_COMMAND} -E env DATNAV=$<TARGET_FILE:datnav>
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/eval/check_metrics.sh ${CMAKE_CURRENT_SOURCE_DIR}/eval)
datnav_add_test(test_offline eval/test_offline.cpp datnav_eval)
datnav_add_test(test_detector_eval eval/test_detector_eval.cpp datnav_eval)
# Offline export read back by Python (json, gzip, h5py), checked against the cache.
add_test(NAME offline_export_python
         COMMAND ${CMAKE_COMMAND} -E env DATNAV=$<TARGET_FILE:datnav>
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/eval/check_offline_export.sh ${CMAKE_CURRENT_SOURCE_DIR}/eval)
set_tests_properties(offline_export_python PROPERTIES TIMEOUT 600)
# datnav show / video end to end, with every bad-input path.
add_test(NAME cli_show_video
         COMMAND ${CMAKE_COMMAND} -E env DATNAV=$<TARGET_FILE:datnav> bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_show.sh)
set_tests_properties(cli_show_video PROPERTIES TIMEOUT 600)
# tools/plot.py (python3-matplotlib): training curves and result plots, numbers checked by hand.
add_test(NAME plot_python
         COMMAND ${CMAKE_COMMAND} -E env DATNAV=$<TARGET_FILE:datnav> bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_plot.sh)
# tools/report.py opened in headless Chromium: screenshot, links, figures = metrics --json.
add_test(NAME report_chromium
         COMMAND ${CMAKE_COMMAND} -E env DATNAV=$<TARGET_FILE:datnav> bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_report.sh)
set_tests_properties(report_chromium PROPERTIES TIMEOUT 600)
# Every table the docs publish from committed records (results/) equals what
# `datnav table` gives on them (issues 24, 25).
add_test(NAME doc_tables_from_results
         COMMAND ${CMAKE_COMMAND} -E env DATNAV=$<TARGET_FILE:datnav>
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_doc_tables.sh)
