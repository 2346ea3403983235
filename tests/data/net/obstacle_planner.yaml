# serve's planner for obstacle_walk.yaml (its planner section; see there why Q* is 0.15 m).
planner: {eta: 0.01, zeta: 1.0, q_star: 0.15, d_goal_star: 10.0, alpha: 0.01, epsilon: 1.0e-3, max_iterations: 200000, goal_tolerance: 0.01, max_step: 0.05}
