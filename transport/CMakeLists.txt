# xgdrl_transport: ZeroMQ sockets, the wire envelope, the frame codec, the
# config loader, the roles' command-line prologue and the shutdown-signal
# helper shared by every process.
xgdrl_add_library(xgdrl_transport
  SOURCES socket.cc envelope.cc frame_codec.cc frame_decode.cc png_writer.cc
          config_loader.cc shutdown.cc
          control_auth.cc weights_subscriber.cc role_command_line.cc curve.cc
          zap_handler.cc
  DEPS xgdrl_common xgdrl_proto PkgConfig::ZMQ
  PRIVATE_DEPS opencv_core opencv_imgcodecs)

xgdrl_add_binary(xgdrl-keygen SOURCES keygen_main.cc DEPS xgdrl_transport)
