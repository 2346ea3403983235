# The command line: a library (tested in-process) and the `quadtrack` binary.
# Each component's commands are one file here, registered by cli.cpp when the
# component is built (QUADTRACK_WITH_<COMPONENT>).
add_library(quadtrack_cli STATIC cli.cpp cmd_core.cpp cmd_walk.cpp cmd_schema.cpp)
target_compile_options(quadtrack_cli PRIVATE ${QUADTRACK_WARNINGS})
target_include_directories(quadtrack_cli PUBLIC ${PROJECT_SOURCE_DIR})
# Every built layer the CLI uses (cmake/layers.json).
quadtrack_link_layers(quadtrack_cli cli OPTIONAL)
target_link_libraries(quadtrack_cli PUBLIC CLI11::CLI11)
quadtrack_precompile_headers(quadtrack_cli ${QUADTRACK_LAYER_cli_EXTERNAL})

if(QUADTRACK_WITH_VISION)
  target_sources(quadtrack_cli PRIVATE cmd_vision.cpp walk_video.cpp)
  target_compile_definitions(quadtrack_cli PRIVATE QUADTRACK_WITH_VISION=1)
endif()
if(QUADTRACK_WITH_VERIFY)
  target_sources(quadtrack_cli PRIVATE cmd_verify.cpp)
  target_compile_definitions(quadtrack_cli PRIVATE QUADTRACK_WITH_VERIFY=1)
endif()
if(QUADTRACK_WITH_TUNE)
  target_sources(quadtrack_cli PRIVATE cmd_tune.cpp)
  target_compile_definitions(quadtrack_cli PRIVATE QUADTRACK_WITH_TUNE=1)
endif()

if(QUADTRACK_WITH_PHYSICS)
  target_sources(quadtrack_cli PRIVATE cmd_physics.cpp)
  target_compile_definitions(quadtrack_cli PRIVATE QUADTRACK_WITH_PHYSICS=1)
  if(QUADTRACK_WITH_VISION)
    target_compile_definitions(quadtrack_cli PRIVATE QUADTRACK_WITH_LOOP=1)
  endif()
endif()

if(TARGET quadtrack_net)
  target_sources(quadtrack_cli PRIVATE cmd_net.cpp)
  target_link_libraries(quadtrack_cli PUBLIC quadtrack_net)
  target_compile_definitions(quadtrack_cli PRIVATE QUADTRACK_WITH_NET=1)
endif()

add_executable(quadtrack main.cpp)
target_compile_options(quadtrack PRIVATE ${QUADTRACK_WARNINGS})
target_link_libraries(quadtrack PRIVATE quadtrack_cli)
set_target_properties(quadtrack PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
install(TARGETS quadtrack RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
