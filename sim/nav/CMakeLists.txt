# datnav_nav: the Bullet world of a scene, the agent's motion, the navigation
# graph and its shortest paths, ray visibility, and World (scene + physics +
# graph). Bullet is private.
add_library(datnav_nav
  src/physics.cpp
  src/motion.cpp
  src/nav_graph.cpp
  src/visibility.cpp
  src/world.cpp
)
target_include_directories(datnav_nav PUBLIC include)
target_link_libraries(datnav_nav
  PUBLIC datnav_assets
  PRIVATE datnav_warnings PkgConfig::BULLET)
