cmake_minimum_required(VERSION 3.16)
project(quadtrack VERSION 0.1.0 DESCRIPTION "Quadruped path tracking with potential functions"
        LANGUAGES CXX)

set(QUADTRACK_TOP_LEVEL OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(QUADTRACK_TOP_LEVEL ON)
endif()

if(QUADTRACK_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

if(QUADTRACK_TOP_LEVEL)
  option(QUADTRACK_BUILD_BENCH "Build the quadtrack-bench benchmarks" ON)
  option(QUADTRACK_BUILD_EXAMPLES "Build the examples" ON)
  option(QUADTRACK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
  option(QUADTRACK_BUILD_FUZZ "Build the libFuzzer targets of fuzz/ (clang only; ASan + UBSan)" OFF)
  include(CTest)
endif()
# The optional components (the core, io, app and the CLI are always built);
# the CLI registers the commands of those that are on.
option(QUADTRACK_WITH_VISION "Build quadtrack::vision (OpenCV, Ceres): detect, render, calibrate camera" ON)
option(QUADTRACK_WITH_TUNE "Build quadtrack::tune (Ceres, NLopt): calibrate leg, tune" ON)
option(QUADTRACK_WITH_VERIFY "Build quadtrack::verify (Ipopt, NLopt): reach, verify" ON)
# MPI scale-out of tune and verify lyapunov: on when an MPI is found.
find_package(MPI COMPONENTS CXX QUIET)
option(QUADTRACK_WITH_MPI "Scale tune and verify lyapunov out over MPI ranks (mpirun)" ${MPI_CXX_FOUND})
if(QUADTRACK_WITH_MPI AND NOT MPI_CXX_FOUND)
  find_package(MPI COMPONENTS CXX REQUIRED)
endif()
# Physics is on when MuJoCo 2.2 is found (Debian's libmujoco-dev, whose CMake
# package also needs libqhull-dev); -DQUADTRACK_WITH_PHYSICS=OFF builds without.
find_package(mujoco 2.2 QUIET)
option(QUADTRACK_WITH_PHYSICS "Build quadtrack::physics (MuJoCo): walk --physics, export mjcf" ${mujoco_FOUND})
# The robot link (src/net/: serve, sim, the wire format): on when Protocol
# Buffers and cppzmq are found (Debian's libprotobuf-dev, protobuf-compiler,
# cppzmq-dev); its commands need physics and vision too.
find_package(Protobuf 3.21 QUIET)
find_package(cppzmq QUIET)
set(QUADTRACK_NET_FOUND OFF)
if(Protobuf_FOUND AND cppzmq_FOUND)
  set(QUADTRACK_NET_FOUND ON)
endif()
option(QUADTRACK_WITH_NET "Build quadtrack::net (ZeroMQ, Protocol Buffers): serve, sim, replay" ${QUADTRACK_NET_FOUND})
if(NOT QUADTRACK_TOP_LEVEL)
  set(QUADTRACK_BUILD_BENCH OFF)
  set(QUADTRACK_BUILD_EXAMPLES OFF)
  set(QUADTRACK_SANITIZE OFF)
  set(QUADTRACK_BUILD_FUZZ OFF)
endif()

# The fuzzers (QUADTRACK_BUILD_FUZZ) run under ASan + UBSan too, so a build
# with both options (CI's sanitizer stage, clang) compiles the libraries once
# for the tests and the fuzzers; fuzz/CMakeLists.txt adds libFuzzer's coverage
# to the libraries the fuzzers link.
if(QUADTRACK_SANITIZE OR QUADTRACK_BUILD_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # Under ASan, Eigen switches to its own aligned allocator (it does not trust
  # ASan's malloc alignment), while Debian's prebuilt static Ceres, not
  # instrumented, uses plain malloc: the linker then mixes both for the same
  # Eigen template (one side allocates, the other frees), a heap error that is
  # not ours. ASan's malloc is 16-byte aligned on x86-64, so keep plain malloc.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

include(GNUInstallDirs)

# Precompiled headers per target (cmake/quadtrack_layers.cmake), off by
# default: with GCC 12 here they barely pay. Measured cold, Release, -j1, both
# builds side by side: the core's 18 files took 0.89x the time with them (the
# .gch itself costing as much as two files), io's 6 files 1.66x (its .gch costs
# more than the parsing it saves), because these files' time goes to template
# instantiation and optimisation, not to reading headers. Under ccache they
# would also miss unless its sloppiness is set for them (pch_defines,time_macros).
option(QUADTRACK_PRECOMPILE_HEADERS "Precompile the standard and third-party headers per target" OFF)

# Every quadtrack target compiles with these.
set(QUADTRACK_WARNINGS -Wall -Wextra -Wpedantic)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

# Public headers: include/quadtrack/<component>/x.hpp, included as
# "quadtrack/<component>/x.hpp". Private headers sit beside their sources and
# are included by their repository path ("verify/ipopt_problems.hpp").
# The layers are in cmake/layers.json (docs/architecture.md shows them);
# cmake/check_layers.py checks every include line against them.

# Where the package's CMake files go (each library target exports its own).
set(QUADTRACK_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/quadtrack)

# The layers and their folders, in dependency order (cmake/layers.json): each
# folder whose options are on; each library target is linked to the layers it
# uses and looks for its own packages there.
include(cmake/quadtrack_layers.cmake)
quadtrack_read_layers(${PROJECT_SOURCE_DIR}/cmake/layers.json)
quadtrack_add_layer_directories()

if(QUADTRACK_TOP_LEVEL AND BUILD_TESTING)
  add_subdirectory(tests)
endif()
if(QUADTRACK_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(QUADTRACK_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(QUADTRACK_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()

# Man pages from --help (help2man): `cmake --build build --target man` writes
# build/man/quadtrack*.1, one per command the binary was built with.
find_program(QUADTRACK_HELP2MAN help2man)
if(QUADTRACK_TOP_LEVEL AND QUADTRACK_HELP2MAN)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  add_custom_target(man
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/cmake/make_man.py $<TARGET_FILE:quadtrack>
            ${PROJECT_BINARY_DIR}/man ${QUADTRACK_HELP2MAN}
    DEPENDS quadtrack
    COMMENT "Man pages from quadtrack --help")
endif()

# --- CMake package: find_package(quadtrack) ---------------------------------
include(CMakePackageConfigHelpers)
quadtrack_package_components(QUADTRACK_PACKAGE_COMPONENTS)
configure_package_config_file(cmake/quadtrackConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/quadtrackConfig.cmake
                              INSTALL_DESTINATION ${QUADTRACK_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/quadtrackConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/quadtrackConfig.cmake
              ${PROJECT_BINARY_DIR}/quadtrackConfigVersion.cmake
        DESTINATION ${QUADTRACK_CMAKE_DIR})
