target_sources(datnav PRIVATE cmd_scenes.cpp)
