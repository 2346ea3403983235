# The second world of the sim/serve tests (tests/net/serve_sim_test.cpp):
# 0.4 m north with an obstacle to the east of the straight line, so that the
# field bends the path and the server plans around what the camera sees. The
# markers stay apart in the image: the robot's heading disc sits 0.3 m ahead
# of the start along +x, the goal and the obstacle well clear of it.
start: [0, 0]
goal: [0.05, 0.4]
obstacles:
  - {center: [0.22, 0.22], radius: 0.08}
planner: {eta: 0.1, zeta: 1.0, q_star: 1.5, d_goal_star: 10.0, alpha: 0.01, epsilon: 1.0e-3, max_iterations: 200000, goal_tolerance: 0.01, max_step: 0.05}
steps: {r: 0.02}
