# A short open-floor walk (no obstacles): 0.22 m to the north-east, about a
# dozen 2 cm crab steps. Fast enough for docs examples and CLI tests.
start: [0, 0]
goal: [0.2, 0.1]
obstacles: []
planner: {eta: 0.1, zeta: 1.0, q_star: 1.5, d_goal_star: 10.0, alpha: 0.01, epsilon: 1.0e-3, max_iterations: 200000, goal_tolerance: 0.01, max_step: 0.05}
steps: {r: 0.02}
