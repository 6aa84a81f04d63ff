xgdrl_add_library(xgdrl_common
  SOURCES status.cc check.cc flags.cc resource_usage.cc tool_main.cc
          file_read.cc state_spec.cc atomic_file.cc counter_file.cc status_file.cc
  DEPS Threads::Threads ZLIB::ZLIB)
