# datnav_pictures: what datnav draws of episodes and scenes: trajectory figures (show),
# episode videos (video), top-down scene maps (topdown) and their drawing
# primitives (figure_drawing.h).
add_library(datnav_pictures src/trajectory_figure.cpp src/episode_video.cpp src/top_down_map.cpp)
target_include_directories(datnav_pictures PUBLIC include)
target_link_libraries(datnav_pictures
  PUBLIC datnav_eval datnav_agent
  PRIVATE datnav_warnings opencv_core opencv_imgproc)  # files through datnav_base's codec module
