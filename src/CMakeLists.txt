# Adds a quadtrack library target `quadtrack_<name>` with alias quadtrack::<name>,
# installed as the package component <name> (its own export set, so that
# find_package(quadtrack COMPONENTS core) needs nothing but Eigen).
function(quadtrack_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES" ${ARGN})
  add_library(quadtrack_${name} ${ARG_SOURCES})
  add_library(quadtrack::${name} ALIAS quadtrack_${name})
  set_target_properties(quadtrack_${name} PROPERTIES EXPORT_NAME ${name})
  target_compile_options(quadtrack_${name} PRIVATE ${QUADTRACK_WARNINGS})
  target_include_directories(quadtrack_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  install(TARGETS quadtrack_${name} EXPORT quadtrack_${name}Targets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(EXPORT quadtrack_${name}Targets NAMESPACE quadtrack::
          DESTINATION ${QUADTRACK_CMAKE_DIR})
endfunction()

# For a library whose sources sit in a top-level folder (tune/, verify/): its
# headers are included as <quadtrack/<name>/x.hpp>, as the core's are, in the
# build tree through a link of its own (the link for src/ cannot hold a second
# top-level folder). Installing them stays with the caller, which knows which
# headers are public.
function(quadtrack_folder_headers name)
  file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/${name}-include/quadtrack)
  file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/${name}-include/quadtrack/${name}
       SYMBOLIC)
  target_include_directories(quadtrack_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/${name}-include>)
endfunction()

# Installs the headers of the given src/ folders under include/quadtrack/.
function(quadtrack_install_headers)
  foreach(dir ${ARGN})
    install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${dir}
            DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/quadtrack
            FILES_MATCHING PATTERN "*.hpp")
  endforeach()
endfunction()

# The closed-form core: Eigen only (STYLE.md §1).
quadtrack_library(core SOURCES
  common/param_error.cpp
  field/potential_field.cpp
  plan/planner.cpp
  plan/scenario.cpp
  gait/crab_steps.cpp
  leg/leg.cpp
  leg/robot.cpp
  control/controller.cpp
  paper/paper.cpp)
target_link_libraries(quadtrack_core PUBLIC Eigen3::Eigen)

# Parallel loops (a worker pool) for the tuners and verifiers; the core has none.
quadtrack_library(parallel SOURCES common/parallel.cpp)
target_link_libraries(quadtrack_parallel PUBLIC Threads::Threads)
quadtrack_install_headers(common field plan gait leg control paper)

# Files: YAML descriptions, JSON/CSV results.
quadtrack_library(io SOURCES
  io/input_error.cpp
  io/yaml_reader.cpp
  io/config.cpp
  io/files.cpp
  io/results.cpp)
target_link_libraries(quadtrack_io PUBLIC quadtrack_core yaml-cpp nlohmann_json::nlohmann_json)
quadtrack_install_headers(io)

# Jobs that write results folders and figures (what the CLI and examples call).
quadtrack_library(app SOURCES
  app/gnuplot.cpp
  app/figures.cpp
  app/paper_job.cpp)
target_link_libraries(quadtrack_app PUBLIC quadtrack_io)
quadtrack_install_headers(app)

# The command line: a library (tested in-process) and the `quadtrack` binary.
add_library(quadtrack_cli STATIC
  cli/cli.cpp
  cli/cmd_core.cpp)
target_compile_options(quadtrack_cli PRIVATE ${QUADTRACK_WARNINGS})
target_link_libraries(quadtrack_cli PUBLIC quadtrack_app CLI11::CLI11)

add_subdirectory(vision)

add_executable(quadtrack cli/main.cpp)
target_compile_options(quadtrack PRIVATE ${QUADTRACK_WARNINGS})
target_link_libraries(quadtrack PRIVATE quadtrack_cli)
set_target_properties(quadtrack PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
install(TARGETS quadtrack RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
