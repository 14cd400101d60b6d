# The simulator, as five libraries whose edges run one way (docs/design.md):
#   datnav_base    errors, random and hashing, file I/O, checked JSON, the heap,
#                  categories, the benchmark protocol, the worker pool, image
#                  and video codecs (io/)
#   datnav_assets  the Scene model, scene.json, mesh import (assimp), zip archives
#   datnav_nav     Bullet physics, motion, the navigation graph, visibility, World
#   datnav_render  EGL, the renderer, pixel visibility, the detector model
#   datnav_env     environments, the task (rewards, success), planning over an
#                  environment, the state cache, the cached environment, the
#                  offline export
# base <- assets <- nav <- render <- env. datnav_sim is all five, for the
# libraries above that use the whole simulator.
add_subdirectory(base)
add_subdirectory(assets)
add_subdirectory(nav)
add_subdirectory(render)
add_subdirectory(env)

add_library(datnav_sim INTERFACE)
target_link_libraries(datnav_sim INTERFACE datnav_base datnav_assets datnav_nav datnav_render
                                           datnav_env)
