# Canvas backends (OSMesa, CPU) and the CarRacing scene renderer.
xgdrl_add_library(xgdrl_render
  SOURCES canvas.cc cpu_canvas.cc osmesa_canvas.cc smoothscale.cc renderer.cc
    synthetic_scene.cc
  DEPS xgdrl_common
  PRIVATE_DEPS PkgConfig::OSMESA)

xgdrl_add_binary(xgdrl-render-bench
  SOURCES render_bench_main.cc
  DEPS xgdrl_render xgdrl_common)
