# quadtrack::physics: the robot under MuJoCo 2.2. MJCF from the robot
# description, the walk replayed under rigid-body physics, MuJoCo's own
# offscreen renderer through EGL (Mesa's surfaceless platform: no display).
# Its layers and packages are in cmake/layers.json; the core does not depend on it.
quadtrack_library(physics SOURCES
  model.cpp
  simulation.cpp
  walk_replay.cpp
  egl_context.cpp
  offscreen.cpp
  arena_render.cpp
  physics_config.cpp
  walking_robot.cpp
  summary.cpp)
# Public headers need Eigen only; MuJoCo stays inside.
target_link_libraries(quadtrack_physics PRIVATE mujoco::mujoco OpenGL::EGL OpenGL::OpenGL)
