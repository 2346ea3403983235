# Builds inside the quadtrack tree, or on its own against an installed
# quadtrack: cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.16)
project(quadtrack_examples LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

# QUADTRACK_EXAMPLES_CORE_ONLY builds plan_and_track alone, asking the
# installed package for its core component only (which needs Eigen only).
option(QUADTRACK_EXAMPLES_CORE_ONLY "Only the example that needs quadtrack::core" OFF)

if(NOT TARGET quadtrack::core)
  if(QUADTRACK_EXAMPLES_CORE_ONLY)
    find_package(quadtrack 0.1 REQUIRED COMPONENTS core)
  else()
    find_package(quadtrack 0.1 REQUIRED COMPONENTS core app vision tune)
  endif()
endif()

# Plan and track in a few lines: the core only (Eigen).
add_executable(plan_and_track plan_and_track.cpp)
target_link_libraries(plan_and_track PRIVATE quadtrack::core)
if(QUADTRACK_EXAMPLES_CORE_ONLY)
  return()
endif()

# The paper end to end, as `quadtrack run` does it.
add_executable(paper_reproduction paper_reproduction.cpp)
target_link_libraries(paper_reproduction PRIVATE quadtrack::app)

# From a ceiling-camera image to a plan (OpenCV, through quadtrack::vision).
if(TARGET quadtrack::vision)
  add_executable(image_to_plan image_to_plan.cpp)
  target_link_libraries(image_to_plan PRIVATE quadtrack::vision)
endif()

# Leg calibration with Ceres: quadtrack::tune.
if(TARGET quadtrack::tune)
  add_executable(calibrate_leg calibrate_leg.cpp)
  target_link_libraries(calibrate_leg PRIVATE quadtrack::tune)
endif()
