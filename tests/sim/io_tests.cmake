# Checked writes and range-checked JSON (issue 10).
datnav_add_test(test_file_io sim/test_file_io.cpp)
datnav_add_test(test_json_checked sim/test_json_checked.cpp)
