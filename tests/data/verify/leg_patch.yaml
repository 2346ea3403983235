# The paper's leg and controller on a patch of its joint space around home (a
# region small enough for certify tests that run in seconds).
leg: {a: [0.02, 0.06, 0.10], joint_limits: [[-0.2, 0.2], [0.55, 0.95], [-2.5, -2.1]], home: [0.0, 0.7854, -2.3562]}
controller:
  K: [5, 5, 5]
  dt: 0.001
  duration: 3.0
  integrator: rk4
  damping: {sigma_threshold: 0.005, lambda_max: 0.005}
