# quadtrack::tune: offline fitting (Ceres leg calibration, NLopt gain tuning).
# Its layers and packages (Ceres; NLopt's C library with its C++ header
# nlopt.hpp, Debian's libnlopt-dev and libnlopt-cxx-dev) are in cmake/layers.json.

quadtrack_library(tune SOURCES
  leg_calibration.cpp
  measurements.cpp
  scenario_generator.cpp
  optimizer.cpp
  checkpoint.cpp
  planner_tuning.cpp
  controller_tuning.cpp
  tune_json.cpp
  summary.cpp)
# Ceres and NLopt stay out of the public headers.
target_link_libraries(quadtrack_tune PRIVATE Ceres::ceres NLopt::nlopt)
