# The fuzz harnesses (tests/fuzz/fuzz_NAME.cpp), their seed corpora
# (corpus/NAME/) and kept crash inputs (crashes/NAME/), and the library each
# links (datnav_eval unless DATNAV_FUZZ_LIBS_NAME says otherwise).
set(DATNAV_FUZZ_HARNESSES scene_json episodes results ply cache_json checkpoint_config)
set(DATNAV_FUZZ_DIR ${PROJECT_SOURCE_DIR}/tests/fuzz)
set(DATNAV_FUZZ_LIBS_cache_json datnav_sim)
set(DATNAV_FUZZ_LIBS_checkpoint_config datnav_dat_config)
function(datnav_fuzz_libs harness out)
  if(DEFINED DATNAV_FUZZ_LIBS_${harness})
    set(${out} ${DATNAV_FUZZ_LIBS_${harness}} PARENT_SCOPE)
  else()
    set(${out} datnav_eval PARENT_SCOPE)
  endif()
endfunction()
