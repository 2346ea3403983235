# quadtrack::loop: the walk under physics closed through the ceiling camera
# (issue 10 §2-3): the vision renderer and detector at every frame, a pose
# filter, replanning. Needs physics and vision; the CLI uses it.
quadtrack_library(loop SOURCES
  pose_filter.cpp
  ceiling_camera.cpp
  closed_loop.cpp
  lit_arena.cpp)
target_link_libraries(quadtrack_loop PUBLIC quadtrack_physics quadtrack_vision PRIVATE opencv_imgproc)
