# OpenCV image work on rendered frames: gray, frame stack, PNG, MP4.
xgdrl_add_library(xgdrl_image
  SOURCES image.cc image_io.cc frame_stack.cc video_writer.cc
  DEPS xgdrl_common
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)
