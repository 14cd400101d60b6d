# datnav_pictures: trajectory figures and episode videos (datnav show / video), on the hand room.
datnav_add_test(test_trajectory_figure pictures/test_trajectory_figure.cpp datnav_pictures opencv_imgcodecs)
datnav_add_test(test_episode_video pictures/test_episode_video.cpp datnav_pictures opencv_imgcodecs
                opencv_videoio)
