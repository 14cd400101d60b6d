# datnav_eval: episodes, runner, metrics, tables. Filled by the episode-runner
# issue; for now an interface library carrying its edges.
add_library(datnav_eval INTERFACE)
target_include_directories(datnav_eval INTERFACE include)
target_link_libraries(datnav_eval INTERFACE datnav_sim datnav_agent)
