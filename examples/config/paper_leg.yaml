# The paper's leg (Tables II/III) in SI units; K is quadtrack's choice (the
# paper gives none). Optional controller keys are shown with their defaults.
leg: {a: [0.02, 0.06, 0.10], joint_limits: [[-1.5708, 1.5708], [-1.5708, 1.5708], [-3.1416, 3.1416]], home: [0.0, 0.7854, -2.3562]}
controller:
  K: [5, 5, 5]
  dt: 0.001
  duration: 3.0
  integrator: rk4
  damping: {sigma_threshold: 0.005, lambda_max: 0.005}
