find_package(benchmark REQUIRED)
find_package(orocos_kdl REQUIRED)

# One binary, quadtrack-bench, one source file per capability; peers (KDL, ...)
# run in the same binary so that comparisons share the machine's state.
add_executable(quadtrack-bench
  bench_main.cpp
  core_bench.cpp
  vision_bench.cpp
  verify_bench.cpp
  tune_bench.cpp)
target_compile_options(quadtrack-bench PRIVATE -Wall -Wextra)
target_include_directories(quadtrack-bench PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(quadtrack-bench PRIVATE quadtrack::core quadtrack::verify quadtrack::tune
                      benchmark::benchmark
                      ${orocos_kdl_LIBRARIES})
target_link_libraries(quadtrack-bench PRIVATE quadtrack::vision opencv_imgproc opencv_calib3d)
set_target_properties(quadtrack-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
