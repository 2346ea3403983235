# quadtrack::verify: reachability envelope (Ipopt), Lyapunov-decrease and
# descent verification, and the envelope's figure (app's gnuplot runner). Ipopt
# and NLopt stay private (no public header includes them).
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(NLopt REQUIRED)

quadtrack_library(verify SOURCES
  leg_derivatives.cpp
  ipopt_problems.cpp
  reach.cpp
  lyapunov.cpp
  descent.cpp
  report.cpp
  summary.cpp
  reach_figure.cpp
  step_enclosure.cpp
  certify.cpp
  certificate_check.cpp)
# The interval enclosures (interval.hpp) assume that each line's operations are
# rounded one by one: no fused multiply-add.
target_compile_options(quadtrack_verify PRIVATE -ffp-contract=off)
target_link_libraries(quadtrack_verify PUBLIC quadtrack_core quadtrack_io quadtrack_app
                      PRIVATE PkgConfig::IPOPT NLopt::nlopt quadtrack_parallel quadtrack_mpi)
