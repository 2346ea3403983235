# An obstacle smaller than the sim's camera draws it (docs/commands/serve.md,
# "quadtrack sim"): 0.05 m drawn at 0.1 m, so sim warns that the server will
# plan around a larger disc than an in-process walk of this scenario.
start: [0, 0]
goal: [0.05, 0.4]
obstacles:
  - {center: [0.18, 0.18], radius: 0.05}
planner: {eta: 0.01, zeta: 1.0, q_star: 0.15, d_goal_star: 10.0, alpha: 0.01, epsilon: 1.0e-3, max_iterations: 200000, goal_tolerance: 0.01, max_step: 0.05}
steps: {r: 0.02}
