# quadtrack::verify: reachability envelope (Ipopt), Lyapunov-decrease and
# descent verification. Needs core only; Ipopt and NLopt stay private (no
# public header includes them).
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(NLopt REQUIRED)

quadtrack_library(verify SOURCES
  leg_derivatives.cpp
  ipopt_problems.cpp
  reach.cpp
  lyapunov.cpp
  descent.cpp)
# Headers as <quadtrack/verify/x.hpp>, in the build tree too.
quadtrack_folder_headers(verify)
target_link_libraries(quadtrack_verify PUBLIC quadtrack_core
                      PRIVATE PkgConfig::IPOPT NLopt::nlopt quadtrack_parallel)
install(FILES leg_derivatives.hpp reach.hpp lyapunov.hpp descent.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/quadtrack/verify)

# `quadtrack reach` and `quadtrack verify ...`.
target_sources(quadtrack_cli PRIVATE ${PROJECT_SOURCE_DIR}/src/cli/cmd_verify.cpp
                                     ${PROJECT_SOURCE_DIR}/src/cli/verify_report.cpp)
target_link_libraries(quadtrack_cli PUBLIC quadtrack_verify)
