# The paper's world (section V.A, Table I) in SI units. The third obstacle and
# the radii are quadtrack's choice (the paper gives two positions, no radii).
start: [0, 0]
goal: [8, 8]
obstacles:
  - {center: [1, 3], radius: 0.25}
  - {center: [5, 7], radius: 0.25}
  - {center: [4, 3.8], radius: 0.25}
planner: {eta: 0.1, zeta: 1.0, q_star: 1.5, d_goal_star: 10.0, alpha: 0.01, epsilon: 1.0e-3, max_iterations: 200000, goal_tolerance: 0.01, max_step: 0.05}
steps: {r: 0.02}
