# libFuzzer targets: every file a user can feed quadtrack (docs/CONTRIBUTING.md,
# "Fuzzing"). The top level compiles everything with ASan + UBSan when
# QUADTRACK_BUILD_FUZZ is on; libFuzzer's coverage goes to each quadtrack
# target a fuzzer links (below). The vision and tune parsers are compiled here
# from their sources, so that no Ceres, NLopt or Ipopt code (Debian's are
# built with GCC) is linked into a fuzzer.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "QUADTRACK_BUILD_FUZZ needs clang's libFuzzer: configure with "
                      "-DCMAKE_CXX_COMPILER=clang++ (Debian: clang, libfuzzer-14-dev)")
endif()
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs aruco)

add_library(quadtrack_fuzz_vision STATIC
  ${PROJECT_SOURCE_DIR}/src/vision/camera.cpp
  ${PROJECT_SOURCE_DIR}/src/vision/palette.cpp
  ${PROJECT_SOURCE_DIR}/src/vision/vision_config.cpp
  ${PROJECT_SOURCE_DIR}/src/vision/image_io.cpp)
target_include_directories(quadtrack_fuzz_vision PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(quadtrack_fuzz_vision PUBLIC quadtrack_io ${OpenCV_LIBS})

add_library(quadtrack_fuzz_tune STATIC
  ${PROJECT_SOURCE_DIR}/tune/checkpoint.cpp
  ${PROJECT_SOURCE_DIR}/tune/measurements.cpp)
target_include_directories(quadtrack_fuzz_tune PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(quadtrack_fuzz_tune PUBLIC quadtrack_io quadtrack_mpi)

# The robot file's physics section and the MJCF generator (src/physics/):
# plain C++ over the robot description, no MuJoCo call.
add_library(quadtrack_fuzz_physics STATIC
  ${PROJECT_SOURCE_DIR}/src/physics/model.cpp
  ${PROJECT_SOURCE_DIR}/src/physics/physics_config.cpp)
target_include_directories(quadtrack_fuzz_physics PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(quadtrack_fuzz_physics PUBLIC quadtrack_io)

# The certificate checker (verify/certificate_check.cpp, its leaves checked in
# parallel: quadtrack_parallel): Boost.Interval,
# header-only, from the system's include folder as in verify/.
add_library(quadtrack_fuzz_verify STATIC ${PROJECT_SOURCE_DIR}/verify/certificate_check.cpp)
target_include_directories(quadtrack_fuzz_verify PUBLIC ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR})
target_link_libraries(quadtrack_fuzz_verify PUBLIC quadtrack_io quadtrack_parallel)
# As in verify/: the checker's rounding assumes no fused multiply-add.
target_compile_options(quadtrack_fuzz_verify PRIVATE -ffp-contract=off)

# libFuzzer's coverage (edge counters, comparison hooks) on `target` and on
# every quadtrack target it links, each once: only the code a fuzzer runs.
# In a build with the tests too (QUADTRACK_SANITIZE, CI's sanitizer stage) the
# tests link the same core and io, whose counters then run unread.
function(quadtrack_fuzz_coverage target)
  if(NOT TARGET ${target})
    return()
  endif()
  get_target_property(aliased ${target} ALIASED_TARGET)
  if(aliased)
    set(target ${aliased})
  endif()
  get_target_property(imported ${target} IMPORTED)
  get_property(covered GLOBAL PROPERTY QUADTRACK_FUZZ_COVERED)
  if(imported OR target IN_LIST covered)
    return()
  endif()
  set_property(GLOBAL APPEND PROPERTY QUADTRACK_FUZZ_COVERED ${target})
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  get_target_property(libraries ${target} LINK_LIBRARIES)
  foreach(library IN LISTS libraries)
    quadtrack_fuzz_coverage(${library})
  endforeach()
endfunction()

set(QUADTRACK_FUZZERS)
function(quadtrack_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  quadtrack_fuzz_coverage(${name})
  set(QUADTRACK_FUZZERS ${QUADTRACK_FUZZERS} ${name} PARENT_SCOPE)
endfunction()

quadtrack_fuzzer(fuzz_scenario_yaml quadtrack_io)
quadtrack_fuzzer(fuzz_leg_yaml quadtrack_io)
quadtrack_fuzzer(fuzz_robot_yaml quadtrack_io)
quadtrack_fuzzer(fuzz_planner_yaml quadtrack_io)
quadtrack_fuzzer(fuzz_camera_yaml quadtrack_fuzz_vision)
quadtrack_fuzzer(fuzz_palette_yaml quadtrack_fuzz_vision)
quadtrack_fuzzer(fuzz_points_csv quadtrack_fuzz_vision)
quadtrack_fuzzer(fuzz_image quadtrack_fuzz_vision)
quadtrack_fuzzer(fuzz_measurements_csv quadtrack_fuzz_tune)
quadtrack_fuzzer(fuzz_checkpoint quadtrack_fuzz_tune)
quadtrack_fuzzer(fuzz_robot_mjcf quadtrack_fuzz_physics)
quadtrack_fuzzer(fuzz_certificate quadtrack_fuzz_verify)

# The wire format's decoders, one target per message kind (src/net/).
if(TARGET quadtrack_net_wire)
  foreach(kind command state frame status stop redetect)
    quadtrack_fuzzer(fuzz_wire_${kind} quadtrack_net_wire)
  endforeach()
endif()

add_custom_target(quadtrack_fuzzers DEPENDS ${QUADTRACK_FUZZERS})
