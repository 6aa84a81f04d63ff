xgdrl_add_test(image_tests
  SOURCES image_test.cc frame_stack_test.cc video_writer_test.cc
  DEPS xgdrl_image opencv_core opencv_imgcodecs opencv_videoio
  LABELS unit)
