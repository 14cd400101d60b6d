# datnav_pictures: trajectory figures, episode videos and top-down maps (datnav show / video /
# topdown), on the hand room.
datnav_add_test(test_trajectory_figure pictures/test_trajectory_figure.cpp datnav_pictures opencv_imgcodecs)
datnav_add_test(test_episode_video pictures/test_episode_video.cpp datnav_pictures opencv_imgcodecs
                opencv_videoio)
datnav_add_test(test_top_down_map pictures/test_top_down_map.cpp datnav_pictures)
