# datnav_pictures: what datnav draws of episodes: trajectory figures (show),
# episode videos (video) and their drawing primitives (figure_drawing.h).
add_library(datnav_pictures src/trajectory_figure.cpp src/episode_video.cpp)
target_include_directories(datnav_pictures PUBLIC include)
target_link_libraries(datnav_pictures
  PUBLIC datnav_eval datnav_agent
  PRIVATE datnav_warnings opencv_core opencv_imgproc)  # files through datnav_base's codec module
