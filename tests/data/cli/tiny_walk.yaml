# A walk of a few crab steps on an open floor (0.06 m north-east): the output
# contract test's quick run of walk, whose kills must each be cheap.
start: [0, 0]
goal: [0.05, 0.03]
obstacles: []
planner: {eta: 0.1, zeta: 1.0, q_star: 1.5, d_goal_star: 10.0, alpha: 0.01, epsilon: 1.0e-3, max_iterations: 200000, goal_tolerance: 0.01, max_step: 0.05}
steps: {r: 0.02}
