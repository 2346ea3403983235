# quadtrack::tune: offline fitting (Ceres leg calibration, NLopt gain tuning).
# The core does not depend on it.

find_package(Ceres 2.1 REQUIRED)
# NLopt's C library with its C++ header nlopt.hpp (Debian: libnlopt-dev,
# libnlopt-cxx-dev), the same target as quadtrack::verify's.
find_package(NLopt 2.7 REQUIRED)

quadtrack_library(tune SOURCES
  leg_calibration.cpp
  measurements.cpp
  scenario_generator.cpp
  optimizer.cpp
  checkpoint.cpp
  planner_tuning.cpp
  controller_tuning.cpp
  report.cpp
  summary.cpp)
# Ceres and NLopt stay out of the public headers.
target_link_libraries(quadtrack_tune
  PUBLIC quadtrack_io
  PRIVATE Ceres::ceres NLopt::nlopt quadtrack_parallel quadtrack_mpi)
