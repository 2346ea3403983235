# The disc straight ahead of scenario_saddle.yaml, planned with the navigation function.
start: [0, 0]
goal: [5, 0]
obstacles:
  - {center: [2.5, 0], radius: 0.3}
planner: {eta: 0.1, zeta: 1.0, q_star: 1.5, d_goal_star: 10.0, alpha: 0.01, epsilon: 1.0e-3, max_iterations: 200000, goal_tolerance: 0.01, max_step: 0.05, method: navigation}
steps: {r: 0.02}
