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
target_link_libraries(quadtrack_verify PUBLIC quadtrack_core
                      PRIVATE PkgConfig::IPOPT NLopt::nlopt quadtrack_parallel)
