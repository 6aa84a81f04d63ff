# env/render (canvas + renderer) and env/image (OpenCV image work) come first:
# the environment facade below links them. Physics (the sim) links neither.
foreach(sub render image)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()

# --- simulator targets (owned by the physics engineer) below ---

# Track generation (numpy-exact seeding) and track files.
xgdrl_add_library(xgdrl_env_track
  SOURCES numpy_rng.cc track.cc track_io.cc
  DEPS xgdrl_common
  PRIVATE_DEPS opencv_core)
# Seed parity with Gymnasium needs IEEE double arithmetic as Python does it:
# no fused multiply-add contraction (which -march=native would allow).
target_compile_options(xgdrl_env_track PRIVATE -ffp-contract=off)

# The CarRacing-v3 simulator: actions, car dynamics and world on Box2D
# (kept out of the public headers), episode logic, snapshots.
xgdrl_add_library(xgdrl_env_sim
  SOURCES action.cc car_dynamics.cc car_racing_sim.cc
  DEPS xgdrl_common xgdrl_env_track
  PRIVATE_DEPS box2d::box2d)

# The environment facade (sim + renderer + frame stack) and its wrappers.
xgdrl_add_library(xgdrl_env
  SOURCES car_racing_env.cc env_wrappers.cc
  DEPS xgdrl_common xgdrl_env_sim xgdrl_render xgdrl_image)

# xgdrl-env: rollouts and benchmarks (logic in a library, thin main).
xgdrl_add_library(xgdrl_env_cli
  SOURCES tools/env_cli.cc
  DEPS xgdrl_common xgdrl_env xgdrl_env_track xgdrl_image)
xgdrl_add_binary(xgdrl-env
  SOURCES tools/xgdrl_env_main.cc
  DEPS xgdrl_env_cli)
