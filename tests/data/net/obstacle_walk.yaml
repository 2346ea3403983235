# The second world of the sim/serve tests (tests/net/serve_sim_test.cpp):
# 0.4 m north with an obstacle east of the straight line, so that the field
# bends the path west (0.444 m planned against 0.403 m straight) and the
# server plans around what the camera sees. The obstacle is 0.1 m, the
# smallest the ceiling camera draws (CeilingCameraParams::goal_marker_radius:
# a smaller one is drawn that large, and the server, which plans with what it
# detects, would meet a field other than the in-process loop's), and its Q*
# (0.15 m) stops short of the goal (0.156 m from its edge): within it the
# field's minimum leaves the goal (a 0.1 m obstacle at [0.12, 0.2] puts it
# 3.6 cm away, `quadtrack plan` says so). The markers stay apart in the image:
# the robot's heading disc sits 0.3 m ahead of the start along +x, 3 cm from
# the obstacle, and the robot's disc passes 2 cm from it. The paper's
# Q* = 1.5 m would reach the whole arena; the planner here, which serve reads
# from obstacle_planner.yaml, lets the obstacle act within 0.15 m.
start: [0, 0]
goal: [0.05, 0.4]
obstacles:
  - {center: [0.18, 0.18], radius: 0.1}
planner: {eta: 0.01, zeta: 1.0, q_star: 0.15, d_goal_star: 10.0, alpha: 0.01, epsilon: 1.0e-3, max_iterations: 200000, goal_tolerance: 0.01, max_step: 0.05}
steps: {r: 0.02}
