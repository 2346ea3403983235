# quadtrack::verify: reachability envelope (Ipopt), Lyapunov-decrease and
# descent verification, certificates, the envelope's figure. Its layers (core,
# io for the results' JSON, app for the figure, parallel, mpi) and packages are in cmake/layers.json; Ipopt and NLopt
# stay private (no public header includes them).

quadtrack_library(verify SOURCES
  leg_derivatives.cpp
  ipopt_problems.cpp
  reach.cpp
  lyapunov.cpp
  descent.cpp
  verify_json.cpp
  summary.cpp
  reach_figure.cpp
  step_enclosure.cpp
  certify.cpp
  certificate_check.cpp)
# The interval enclosures (interval.hpp) assume that each line's operations are
# rounded one by one: no fused multiply-add.
target_compile_options(quadtrack_verify PRIVATE -ffp-contract=off)
target_link_libraries(quadtrack_verify PRIVATE PkgConfig::IPOPT NLopt::nlopt)
