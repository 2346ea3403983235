# quadtrack::verify: reachability envelope (Ipopt), Lyapunov-decrease and
# descent verification. Needs core only; Ipopt and NLopt stay private (no
# public header includes them).
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(NLopt REQUIRED)

# Headers are included as <quadtrack/verify/x.hpp>, like the core's: in the
# build tree through a link of their own (the src link cannot hold a second
# top-level folder), once installed from include/quadtrack/verify/.
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/verify-include/quadtrack)
file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/verify-include/quadtrack/verify
     SYMBOLIC)

quadtrack_library(verify SOURCES
  leg_derivatives.cpp
  ipopt_problems.cpp
  reach.cpp
  lyapunov.cpp
  descent.cpp)
target_include_directories(quadtrack_verify PUBLIC
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/verify-include>)
target_link_libraries(quadtrack_verify PUBLIC quadtrack_core
                      PRIVATE PkgConfig::IPOPT NLopt::nlopt quadtrack_parallel)
install(FILES leg_derivatives.hpp reach.hpp lyapunov.hpp descent.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/quadtrack/verify)

# `quadtrack reach` and `quadtrack verify ...`.
target_sources(quadtrack_cli PRIVATE ${PROJECT_SOURCE_DIR}/src/cli/cmd_verify.cpp
                                     ${PROJECT_SOURCE_DIR}/src/cli/verify_report.cpp)
target_link_libraries(quadtrack_cli PUBLIC quadtrack_verify)
