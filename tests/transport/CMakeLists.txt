xgdrl_add_test(transport_tests
  SOURCES socket_test.cc envelope_test.cc frame_codec_test.cc
          config_loader_test.cc shutdown_test.cc role_command_line_test.cc
          curve_test.cc png_writer_test.cc
  DEPS xgdrl_transport opencv_core opencv_imgcodecs
  LABELS unit-concurrent)
