# The second world of the sim/serve tests (tests/net/serve_sim_test.cpp):
# 0.4 m north with an obstacle just east of the straight line, so that the
# field bends the path west (0.475 m planned against 0.403 m straight) and the
# server plans around what the camera sees. The markers stay apart in the
# image: the robot's heading disc sits 0.3 m ahead of the start along +x, the
# goal and the obstacle clear of it. The paper's Q* = 1.5 m would reach the
# whole arena and leave a local minimum 0.38 m from the goal (`quadtrack plan`
# on this file with q_star 1.5 says so); the planner here, which serve reads
# from obstacle_planner.yaml, lets the obstacle act within 0.15 m.
start: [0, 0]
goal: [0.05, 0.4]
obstacles:
  - {center: [0.12, 0.2], radius: 0.06}
planner: {eta: 0.01, zeta: 1.0, q_star: 0.15, d_goal_star: 10.0, alpha: 0.01, epsilon: 1.0e-3, max_iterations: 200000, goal_tolerance: 0.01, max_step: 0.05}
steps: {r: 0.02}
