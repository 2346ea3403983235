# quadtrack::loop: the walk under physics closed through the ceiling camera:
# the vision renderer and detector at every frame, a pose filter, replanning.
# Uses core, io, physics and vision (cmake/layers.json); the CLI uses it.
quadtrack_library(loop SOURCES
  pose_filter.cpp
  ceiling_camera.cpp
  closed_loop.cpp
  summary.cpp
  lit_arena.cpp)
target_link_libraries(quadtrack_loop PRIVATE opencv_imgproc)
