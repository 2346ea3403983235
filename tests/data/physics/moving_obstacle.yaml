# The short walk with an obstacle (radius 0.1 m) crossing its path at 8.5 mm/s.
start: [2.0, 2.0]
goal: [2.3, 2.3]
obstacles:
  - {center: [2.45, 1.85], radius: 0.1, velocity: [-0.006, 0.006]}
planner: {eta: 0.1, zeta: 1.0, q_star: 1.5, d_goal_star: 10.0, alpha: 0.01, epsilon: 1.0e-3, max_iterations: 200000, goal_tolerance: 0.01, max_step: 0.05}
steps: {r: 0.02}
