# Adds a quadtrack library target `quadtrack_<name>` with alias quadtrack::<name>,
# installed as the package component <name> (its own export set, so that
# find_package(quadtrack COMPONENTS core) needs nothing but Eigen). <name> is a
# layer of cmake/layers.json: its packages are looked for here and it is linked
# to the layers it uses. Its public headers are include/quadtrack/<name>/ unless
# HEADERS names other folders of include/quadtrack/ (NO_HEADERS: another
# component installs them); private headers are included by repository path.
function(quadtrack_library name)
  cmake_parse_arguments(ARG "NO_HEADERS" "" "SOURCES;HEADERS" ${ARGN})
  if(NOT name IN_LIST QUADTRACK_LAYERS)
    message(FATAL_ERROR "quadtrack_library(${name}): no layer '${name}' in cmake/layers.json")
  endif()
  quadtrack_find_layer_packages(${name})
  add_library(quadtrack_${name} ${ARG_SOURCES})
  quadtrack_link_layers(quadtrack_${name} ${name})
  quadtrack_precompile_headers(quadtrack_${name} ${QUADTRACK_LAYER_${name}_EXTERNAL})
  set_property(GLOBAL APPEND PROPERTY QUADTRACK_COMPONENTS ${name})
  add_library(quadtrack::${name} ALIAS quadtrack_${name})
  set_target_properties(quadtrack_${name} PROPERTIES EXPORT_NAME ${name})
  target_compile_options(quadtrack_${name} PRIVATE ${QUADTRACK_WARNINGS})
  target_include_directories(quadtrack_${name}
    PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${PROJECT_SOURCE_DIR})
  install(TARGETS quadtrack_${name} EXPORT quadtrack_${name}Targets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(EXPORT quadtrack_${name}Targets NAMESPACE quadtrack::
          DESTINATION ${QUADTRACK_CMAKE_DIR})
  if(NOT ARG_HEADERS AND NOT ARG_NO_HEADERS)
    set(ARG_HEADERS ${name})
  endif()
  foreach(dir ${ARG_HEADERS})
    install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/quadtrack/${dir}
            DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/quadtrack)
  endforeach()
endfunction()

# The closed-form core: Eigen only (STYLE.md §1).
quadtrack_library(core
  SOURCES
    common/format.cpp
    common/geometry.cpp
    common/param_error.cpp
    common/fields.cpp
    common/printable.cpp
    common/stop.cpp
    field/potential_field.cpp
    plan/planner.cpp
    plan/escape.cpp
    plan/navigation.cpp
    plan/scenario.cpp
    gait/crab_steps.cpp
    leg/leg.cpp
    leg/robot.cpp
    leg/step_reach.cpp
    control/controller.cpp
    paper/paper.cpp
    walk/stability.cpp
    walk/swing.cpp
    walk/gait_schedule.cpp
    walk/walk.cpp
    walk/servo.cpp
    walk/default_robot.cpp
  HEADERS common field plan gait leg control paper walk)
target_link_libraries(quadtrack_core PUBLIC Eigen3::Eigen)

# Parallel loops (a worker pool) for the tuners and verifiers; the core has none.
# Its header is include/quadtrack/common/parallel.hpp, installed with the core's.
quadtrack_library(parallel SOURCES common/parallel.cpp NO_HEADERS)
target_link_libraries(quadtrack_parallel PUBLIC Threads::Threads)

# Files: YAML descriptions, JSON/CSV results.
quadtrack_library(io SOURCES
  io/input_error.cpp
  io/yaml_reader.cpp
  io/config.cpp
  io/fields_yaml.cpp
  io/input_formats.cpp
  io/output_json.cpp
  io/files.cpp
  io/text.cpp
  io/results.cpp
  io/walk_results.cpp
  io/csv_writer.cpp)
target_link_libraries(quadtrack_io PUBLIC yaml-cpp nlohmann_json::nlohmann_json)

# Jobs that write results folders and figures (what the CLI and examples call).
quadtrack_library(app SOURCES
  app/gnuplot.cpp
  app/figures.cpp
  app/paper_job.cpp
  app/planner_bench.cpp
  app/walk_job.cpp
  app/result_files.cpp)

# Scale-out over MPI ranks (src/mpi/): with MPI when found (QUADTRACK_WITH_MPI),
# else one rank of one; the tuners and verifiers use it either way.
quadtrack_library(mpi SOURCES mpi/mpi.cpp)
if(QUADTRACK_WITH_MPI)
  target_link_libraries(quadtrack_mpi PRIVATE MPI::MPI_CXX)
  target_compile_definitions(quadtrack_mpi PRIVATE QUADTRACK_WITH_MPI=1)
endif()
