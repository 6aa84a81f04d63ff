# OpenCV only for the INTER_AREA reference in the AA test.
xgdrl_add_test(render_tests
  SOURCES canvas_test.cc renderer_test.cc smoothscale_test.cc
  DEPS xgdrl_render opencv_core opencv_imgproc
  LABELS unit)
