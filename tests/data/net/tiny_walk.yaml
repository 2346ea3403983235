# The shortest walk of the sim/serve fault tests (tests/net/serve_sim_test.cpp):
# 9 cm to the north-east, five 2 cm crab steps, so that a test that walks it
# twice (a restarted robot starts again at the start) stays short.
start: [0, 0]
goal: [0.08, 0.04]
obstacles: []
planner: {eta: 0.1, zeta: 1.0, q_star: 1.5, d_goal_star: 10.0, alpha: 0.01, epsilon: 1.0e-3, max_iterations: 200000, goal_tolerance: 0.01, max_step: 0.05}
steps: {r: 0.02}
