# Canvas backends (OSMesa, CPU) and the CarRacing scene renderer.
xgdrl_add_library(xgdrl_render
  SOURCES canvas.cc cpu_canvas.cc osmesa_canvas.cc smoothscale.cc renderer.cc
    synthetic_scene.cc
  DEPS xgdrl_common
  PRIVATE_DEPS ${CMAKE_DL_LIBS})
# Only the headers of OSMesa: the library is dlopened (osmesa_canvas.cc).
target_include_directories(xgdrl_render PRIVATE ${OSMESA_INCLUDE_DIRS})

xgdrl_add_binary(xgdrl-render-bench
  SOURCES render_bench_main.cc
  DEPS xgdrl_render xgdrl_common)
