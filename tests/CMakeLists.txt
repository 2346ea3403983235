find_package(doctest REQUIRED)
find_package(rapidcheck REQUIRED)
include(${doctest_DIR}/doctest.cmake)

add_library(quadtrack_test_support STATIC support/test_main.cpp)
target_link_libraries(quadtrack_test_support PUBLIC doctest::doctest rapidcheck Eigen3::Eigen)
# Test helpers as "support/x.hpp"; private headers of the libraries by repository path.
target_include_directories(quadtrack_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR})
target_compile_definitions(quadtrack_test_support PUBLIC
  QUADTRACK_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  QUADTRACK_BINARY="$<TARGET_FILE:quadtrack>")

# One test binary per library; one source file per concept. Every doctest
# TEST_CASE becomes its own CTest test, so `ctest -j2` runs them in parallel.
# COST: CTest starts the costliest tests first in a parallel run (-j2 in CI),
# so a long test is not left to run alone on one core at the end. Each binary's
# is about the seconds of its longest case in Release on 2 cores (CTest keeps
# no history in CI's fresh build trees); unset, 0.
function(quadtrack_test_binary name)
  cmake_parse_arguments(ARG "" "COST" "SOURCES;LIBS" ${ARGN})
  if(NOT DEFINED ARG_COST)
    set(ARG_COST 0)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_compile_options(${name} PRIVATE ${QUADTRACK_WARNINGS})
  target_link_libraries(${name} PRIVATE quadtrack_test_support ${ARG_LIBS})
  set(pch eigen json doctest rapidcheck)
  if(quadtrack_cli IN_LIST ARG_LIBS)
    list(APPEND pch cli11)
  endif()
  quadtrack_precompile_headers(${name} ${pch})
  # A fixed rapidcheck seed keeps CI reproducible; override RC_PARAMS to explore.
  doctest_discover_tests(${name} TEST_PREFIX "${name}: "
                         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                         PROPERTIES ENVIRONMENT "RC_PARAMS=seed=20261212 max_success=200"
                                    COST ${ARG_COST})
endfunction()


quadtrack_test_binary(core_tests
  SOURCES core/field_test.cpp core/planner_test.cpp core/crab_steps_test.cpp core/leg_test.cpp
          core/controller_test.cpp core/paper_test.cpp core/parallel_test.cpp
          core/repulsion_test.cpp core/planner_methods_test.cpp core/error_message_test.cpp
  LIBS quadtrack::core quadtrack::parallel)

quadtrack_test_binary(alloc_tests
  SOURCES core/alloc_test.cpp
  LIBS quadtrack::core)

quadtrack_test_binary(io_tests
  SOURCES io/config_test.cpp io/files_test.cpp io/outputs_test.cpp io/text_test.cpp io/robot_config_test.cpp
          io/planner_method_config_test.cpp io/fields_test.cpp io/output_json_test.cpp
  LIBS quadtrack::io)

quadtrack_test_binary(cli_tests
  SOURCES cli/cli_test.cpp cli/bench_planners_cli_test.cpp
  LIBS quadtrack_cli)
add_dependencies(cli_tests quadtrack)
# The core commands' tests check the optional components' extensions where built.
foreach(component VISION TUNE VERIFY)
  if(QUADTRACK_WITH_${component})
    target_compile_definitions(cli_tests PRIVATE QUADTRACK_WITH_${component}=1)
  endif()
endforeach()

# The output contract over the command registry (docs/commands/outputs.md):
# every declared output flag gets the hostile-output matrix, every
# results-writing one 20 kills; whatever components are built.
quadtrack_test_binary(contract_tests COST 400
  SOURCES cli/output_contract_test.cpp cli/input_bounds_test.cpp
  LIBS quadtrack_cli)
add_dependencies(contract_tests quadtrack)
foreach(component VISION TUNE VERIFY PHYSICS)
  if(QUADTRACK_WITH_${component})
    target_compile_definitions(contract_tests PRIVATE QUADTRACK_WITH_${component}=1)
  endif()
endforeach()
if(TARGET quadtrack_net)  # serve and sim are registered (net needs physics and vision)
  target_compile_definitions(contract_tests PRIVATE QUADTRACK_WITH_NET=1)
endif()

if(QUADTRACK_WITH_VISION)
  quadtrack_test_binary(vision_tests
    SOURCES vision/camera_test.cpp vision/palette_test.cpp vision/circle_fit_test.cpp
            vision/detect_test.cpp vision/homography_test.cpp vision/render_test.cpp
            vision/robot_pose_test.cpp vision/shading_test.cpp vision/lit_corpus_test.cpp vision/blobs_test.cpp
            vision/cli_test.cpp
    LIBS quadtrack::vision quadtrack_cli opencv_imgproc opencv_imgcodecs opencv_calib3d)
endif()

if(QUADTRACK_WITH_VERIFY)
  quadtrack_test_binary(verify_tests COST 60
    SOURCES verify/leg_derivatives_test.cpp verify/reach_test.cpp verify/lyapunov_test.cpp
            verify/descent_test.cpp verify/interval_test.cpp verify/step_enclosure_test.cpp
            verify/certify_test.cpp verify/certificate_mpfi_test.cpp verify/stop_test.cpp
    LIBS quadtrack::verify)
  # The second interval library of the certificate test (MPFI on MPFR and GMP, Debian's libmpfi-dev).
  find_path(MPFI_INCLUDE_DIR mpfi.h REQUIRED)
  find_library(MPFI_LIBRARY mpfi REQUIRED)
  find_library(MPFR_LIBRARY mpfr REQUIRED)
  find_library(GMP_LIBRARY gmp REQUIRED)
  target_include_directories(verify_tests PRIVATE ${MPFI_INCLUDE_DIR})
  target_link_libraries(verify_tests PRIVATE ${MPFI_LIBRARY} ${MPFR_LIBRARY} ${GMP_LIBRARY})
  # The checker's enclosure is compiled here too: as in verify/, no fused multiply-add.
  set_source_files_properties(verify/certificate_mpfi_test.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

  quadtrack_test_binary(verify_cli_tests
    SOURCES verify/verify_cli_test.cpp
    LIBS quadtrack_cli)
  add_dependencies(verify_cli_tests quadtrack)
endif()

if(QUADTRACK_WITH_TUNE)
  # quadtrack::tune; the residual test evaluates Ceres cost functions itself.
  find_package(Ceres 2.1 REQUIRED)
  quadtrack_test_binary(tune_tests COST 30
    SOURCES tune/leg_calibration_test.cpp tune/measurements_test.cpp tune/checkpoint_test.cpp
            tune/optimizer_test.cpp tune/scenario_generator_test.cpp tune/planner_tuning_test.cpp
            tune/controller_tuning_test.cpp tune/planner_methods_success_test.cpp
            tune/generator_solvability_test.cpp tune/planner_generalisation_test.cpp
    LIBS quadtrack::tune Ceres::ceres)

  quadtrack_test_binary(tune_cli_tests
    SOURCES tune/tune_cli_test.cpp
    LIBS quadtrack_cli)
  add_dependencies(tune_cli_tests quadtrack)
endif()

# Outputs that never destroy data, bounds at the libraries, the kill test
# (docs/commands/outputs.md): the commands of every component, in-process and as
# processes.
if(QUADTRACK_WITH_VISION AND QUADTRACK_WITH_TUNE AND QUADTRACK_WITH_VERIFY)
  quadtrack_test_binary(robust_cli_tests COST 200
    SOURCES cli/outputs_test.cpp cli/bounds_test.cpp cli/kill_test.cpp
    LIBS quadtrack_cli)
  add_dependencies(robust_cli_tests quadtrack)
endif()

# The robot link (src/net/): the wire format and its transport; sim and serve
# as processes (docs/commands/serve.md).
if(TARGET quadtrack_net_wire)
  quadtrack_test_binary(net_tests
    SOURCES net/wire_test.cpp net/transport_test.cpp net/latency_test.cpp net/realtime_test.cpp
            net/socket_thread_test.cpp net/bounded_worker_test.cpp net/frame_worker_test.cpp
    LIBS quadtrack_net_wire quadtrack_core)
endif()
if(TARGET quadtrack_net)
  quadtrack_test_binary(net_cli_tests
    SOURCES net/serve_sim_test.cpp net/pilot_test.cpp
    LIBS quadtrack_net quadtrack_net_wire quadtrack_cli)
  add_dependencies(net_cli_tests quadtrack)
endif()

# The layer check (cmake/check_layers.py, against cmake/layers.json) on the tree,
# and on a tree with planted violations that it must catch.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layers_every_include_line_respects_the_layers
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/cmake/check_layers.py ${PROJECT_SOURCE_DIR})
add_test(NAME layers_planted_violations_are_caught
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/cmake/check_layers.py
                 ${CMAKE_CURRENT_SOURCE_DIR}/data/layers/planted
                 --expect-violation "core may not use cli"
                 --expect-violation "core may not include <opencv2/core.hpp>"
                 --expect-violation "public headers may not include <nlopt.hpp>"
                 --expect-violation "unused edge: tune may use mpi, but no file of tune includes")

# Every test case reaches ctest whole: a ';' in a TEST_CASE name splits it into
# two ctest tests that run nothing (cmake/check_test_names.py).
add_test(NAME layers_every_test_case_name_is_one_ctest_test
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/cmake/check_test_names.py
                 ${CMAKE_CURRENT_SOURCE_DIR})

# One seed, one sample on every compiler: no call takes two random draws as
# arguments (cmake/check_draw_order.py; the Release suite is gcc's, the
# sanitizer build clang's), and the check finds the planted ones.
add_test(NAME layers_random_draws_are_sequenced
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/cmake/check_draw_order.py
                 ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/tune
                 ${PROJECT_SOURCE_DIR}/verify ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/bench
                 ${PROJECT_SOURCE_DIR}/fuzz ${PROJECT_SOURCE_DIR}/examples ${PROJECT_SOURCE_DIR}/python)
add_test(NAME layers_planted_unsequenced_draws_are_caught
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/cmake/check_draw_order.py --expect 4
                 ${CMAKE_CURRENT_SOURCE_DIR}/data/draw_order)

# A described field's flag is spelled once, in its description: the CLI binds
# and names it through flagName (cmake/check_flag_literals.py), and the check
# finds the planted literals.
add_test(NAME layers_described_flags_are_spelled_once
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/cmake/check_flag_literals.py
                 ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/tune
                 ${PROJECT_SOURCE_DIR}/verify)
add_test(NAME layers_planted_flag_literals_are_caught
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/cmake/check_flag_literals.py --expect 4
                 ${CMAKE_CURRENT_SOURCE_DIR}/data/flag_literals)

# The docs: every `$ quadtrack ...` example of README.md and docs/ run and its
# output compared with the page (cmake/check_docs_examples.py), and the checker
# itself on a page that matches and on one whose examples went stale. Debian's
# python3 (python3-yaml, python3-jsonschema), not whichever python3 is first on PATH.
find_program(QUADTRACK_DOCS_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT QUADTRACK_DOCS_PYTHON)
  set(QUADTRACK_DOCS_PYTHON ${Python3_EXECUTABLE})
endif()
set(QUADTRACK_DOCS_CHECK ${QUADTRACK_DOCS_PYTHON} ${PROJECT_SOURCE_DIR}/cmake/check_docs_examples.py
    --bin $<TARGET_FILE_DIR:quadtrack> --root ${PROJECT_SOURCE_DIR})
add_test(NAME docs_every_example_matches_its_page COMMAND ${QUADTRACK_DOCS_CHECK})
add_test(NAME docs_checker_accepts_examples_that_match
         COMMAND ${QUADTRACK_DOCS_CHECK} ${CMAKE_CURRENT_SOURCE_DIR}/data/docs/fresh.md)
add_test(NAME docs_checker_fails_on_stale_examples
         COMMAND ${QUADTRACK_DOCS_CHECK} ${CMAKE_CURRENT_SOURCE_DIR}/data/docs/stale.md
                 --expect-mismatch "stale.md:6: '$ quadtrack plan"
                 --expect-mismatch "stale.md:13: '$ quadtrack plan"
                 --expect-mismatch "stale.md:21: '$ quadtrack track"
                 --expect-mismatch "stale.md:28: '$ quadtrack plan --scenario examples/config/no_such_scenario.yaml' exited 2")
# Real --json outputs and written files of every command family, and the
# example YAML inputs, against docs/schemas/ (cmake/check_schemas.py); the
# layer diagram and the components table of docs/architecture.md against cmake/layers.json.
add_test(NAME docs_schemas_every_output_and_input_validates
         COMMAND ${QUADTRACK_DOCS_PYTHON} ${PROJECT_SOURCE_DIR}/cmake/check_schemas.py
                 --bin $<TARGET_FILE_DIR:quadtrack> --root ${PROJECT_SOURCE_DIR})
# The schemas of the input files and of the JSON outputs and the docs' key
# tables are generated from the field and output descriptions (`quadtrack
# schema`); a stale copy fails (the second test: the check on a stale copy).
add_test(NAME docs_generated_schemas_and_key_tables_match_the_fields
         COMMAND ${QUADTRACK_DOCS_PYTHON} ${PROJECT_SOURCE_DIR}/cmake/check_generated.py
                 --bin $<TARGET_FILE_DIR:quadtrack> --root ${PROJECT_SOURCE_DIR})
add_test(NAME docs_generated_check_fails_on_a_stale_schema
         COMMAND ${QUADTRACK_DOCS_PYTHON} ${PROJECT_SOURCE_DIR}/cmake/check_generated.py
                 --bin $<TARGET_FILE_DIR:quadtrack>
                 --stale plan=${CMAKE_CURRENT_SOURCE_DIR}/data/docs/stale_plan.schema.json)
# The two longest of the suite (every documented command, every --json output):
# started first (COST, above).
set_tests_properties(docs_schemas_every_output_and_input_validates PROPERTIES COST 180)
set_tests_properties(docs_every_example_matches_its_page PROPERTIES COST 110)
add_test(NAME docs_architecture_shows_the_layers
         COMMAND ${QUADTRACK_DOCS_PYTHON} ${PROJECT_SOURCE_DIR}/cmake/check_docs_layers.py
                 ${PROJECT_SOURCE_DIR})
add_test(NAME docs_schemas_check_fails_on_a_stale_schema
         COMMAND ${QUADTRACK_DOCS_PYTHON} ${PROJECT_SOURCE_DIR}/cmake/check_schemas.py
                 --bin $<TARGET_FILE_DIR:quadtrack> --root ${PROJECT_SOURCE_DIR} --only plan
                 --schema plan=${CMAKE_CURRENT_SOURCE_DIR}/data/docs/stale_plan.schema.json
                 --expect-problem "against plan.schema.json: (top): 'step_count' is a required property"
                 --expect-problem "against plan.schema.json: (top): Additional properties are not allowed ('method', 'steps' were unexpected)"
                 --expect-problem "against plan.schema.json: iterations: 753 is not of type 'string'")

# The whole robot walks (docs/commands/walk.md): the core walk library and the robot file.
quadtrack_test_binary(walk_tests COST 40
  SOURCES walk/stability_test.cpp walk/swing_test.cpp walk/walk_test.cpp walk/robot_file_test.cpp
          walk/servo_test.cpp walk/stop_test.cpp walk/leg_order_test.cpp
  LIBS quadtrack::io)
target_compile_definitions(walk_tests PRIVATE QUADTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

quadtrack_test_binary(walk_cli_tests
  SOURCES walk/walk_cli_test.cpp
  LIBS quadtrack_cli)
add_dependencies(walk_cli_tests quadtrack)
target_compile_definitions(walk_cli_tests PRIVATE QUADTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(QUADTRACK_WITH_PHYSICS)
  quadtrack_test_binary(physics_tests
    SOURCES physics/model_test.cpp physics/walk_replay_test.cpp physics/physics_config_test.cpp
            physics/animation_test.cpp
    LIBS quadtrack::physics)
  quadtrack_test_binary(physics_cli_tests
    SOURCES physics/physics_cli_test.cpp
    LIBS quadtrack_cli)
  add_dependencies(physics_cli_tests quadtrack)
endif()
# tune gait: the gait tuned under the walk's constraints and MuJoCo.
if(TARGET quadtrack_gaittune)
  quadtrack_test_binary(gaittune_tests
    SOURCES gaittune/gait_tuning_test.cpp
    LIBS quadtrack_gaittune quadtrack::io)
  target_compile_definitions(gaittune_tests PRIVATE QUADTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
if(QUADTRACK_WITH_PHYSICS AND QUADTRACK_WITH_VISION)
  quadtrack_test_binary(loop_tests
    SOURCES loop/pose_filter_test.cpp loop/ceiling_camera_test.cpp loop/closed_loop_heading_test.cpp
    LIBS quadtrack::loop opencv_core)
  quadtrack_test_binary(lit_tests
    SOURCES loop/lit_arena_test.cpp
    LIBS quadtrack::loop opencv_core opencv_imgproc)
  # Writes the committed lit corpus (tests/data/vision/lit/); not run by CTest.
  add_executable(make_lit_corpus loop/make_lit_corpus.cpp)
  target_compile_options(make_lit_corpus PRIVATE ${QUADTRACK_WARNINGS})
  target_link_libraries(make_lit_corpus PRIVATE quadtrack::loop opencv_imgcodecs)
  quadtrack_test_binary(loop_cli_tests
    SOURCES loop/loop_cli_test.cpp
    LIBS quadtrack_cli)
  add_dependencies(loop_cli_tests quadtrack)
endif()

# The docs' Python status client (python3-zmq, python3-protobuf) on a real walk.
if(TARGET quadtrack_net)
  find_program(QUADTRACK_PROTOC protoc)
  add_test(NAME net_python_status_client_stops_a_walk
           COMMAND ${QUADTRACK_DOCS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/net/python_client_test.py
                   $<TARGET_FILE:quadtrack> ${QUADTRACK_PROTOC} ${PROJECT_SOURCE_DIR})
  set_tests_properties(net_python_status_client_stops_a_walk PROPERTIES TIMEOUT 600)
  # The soak (tests/net/soak.py), short: 30 s of robot time in lockstep on the
  # paper's world at 5 frames/s, each process's RSS within 20 MB of its value
  # at 10 s; about 20-60 s of wall time on 2 cores (0.5-1.5x real time). The
  # 10-minute run's figures are in docs/commands/serve.md ("Soak").
  add_test(NAME net_soak_rss_stays_within_20_mb
           COMMAND ${QUADTRACK_DOCS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/net/soak.py
                   $<TARGET_FILE:quadtrack> ${QUADTRACK_PROTOC} ${PROJECT_SOURCE_DIR}
                   --sim-seconds 30 --baseline-seconds 10 --bound-mb 20 --trace-every 10 --limit-s 500)
  set_tests_properties(net_soak_rss_stays_within_20_mb PROPERTIES TIMEOUT 600 COST 60)
endif()
