# The command line: a library (tested in-process) and the `quadtrack` binary.
# Each component's commands are one file here, registered by cli.cpp when the
# component is built (QUADTRACK_WITH_<COMPONENT>).
add_library(quadtrack_cli STATIC cli.cpp cmd_core.cpp)
target_compile_options(quadtrack_cli PRIVATE ${QUADTRACK_WARNINGS})
target_include_directories(quadtrack_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(quadtrack_cli PUBLIC quadtrack_app quadtrack_mpi CLI11::CLI11)

if(QUADTRACK_WITH_VISION)
  target_sources(quadtrack_cli PRIVATE cmd_vision.cpp)
  target_link_libraries(quadtrack_cli PUBLIC quadtrack_vision)
  target_compile_definitions(quadtrack_cli PRIVATE QUADTRACK_WITH_VISION=1)
endif()
if(QUADTRACK_WITH_VERIFY)
  target_sources(quadtrack_cli PRIVATE cmd_verify.cpp verify_report.cpp)
  target_link_libraries(quadtrack_cli PUBLIC quadtrack_verify)
  target_compile_definitions(quadtrack_cli PRIVATE QUADTRACK_WITH_VERIFY=1)
endif()
if(QUADTRACK_WITH_TUNE)
  target_sources(quadtrack_cli PRIVATE cmd_tune.cpp)
  target_link_libraries(quadtrack_cli PUBLIC quadtrack_tune)
  target_compile_definitions(quadtrack_cli PRIVATE QUADTRACK_WITH_TUNE=1)
endif()

add_executable(quadtrack main.cpp)
target_compile_options(quadtrack PRIVATE ${QUADTRACK_WARNINGS})
target_link_libraries(quadtrack PRIVATE quadtrack_cli)
set_target_properties(quadtrack PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
install(TARGETS quadtrack RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
