# The fuzz harnesses (tests/fuzz/fuzz_NAME.cpp), their seed corpora
# (corpus/NAME/) and kept crash inputs (crashes/NAME/).
set(DATNAV_FUZZ_HARNESSES scene_json episodes results ply)
set(DATNAV_FUZZ_DIR ${PROJECT_SOURCE_DIR}/tests/fuzz)
