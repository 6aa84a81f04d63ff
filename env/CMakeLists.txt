# env/render (canvas + renderer) and env/image (OpenCV image work) come first:
# the environment facade below links them. Physics (the sim) links neither.
foreach(sub render image)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()

# --- simulator targets (owned by the physics engineer) below ---
