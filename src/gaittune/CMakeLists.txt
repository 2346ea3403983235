# quadtrack::gaittune: `tune gait`, the walking robot's gait tuned with NLopt
# (through quadtrack::tune's optimizer and checkpoints) under the kinematic
# walk's constraints and a MuJoCo check (quadtrack::physics). Its layers are in
# cmake/layers.json; built when tune and physics both are.
quadtrack_library(gaittune SOURCES
  gait_tuning.cpp)
# yaml-cpp for the tuned robot file (the input file with the gait changed).
target_link_libraries(quadtrack_gaittune PRIVATE yaml-cpp)
