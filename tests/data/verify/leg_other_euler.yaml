# leg_other.yaml with explicit Euler (the certified max-dt figures, docs/commands/verify.md): longer
# links than the paper's and a lower gain, the paper's joint limits and home.
leg: {a: [0.025, 0.07, 0.11], joint_limits: [[-1.5708, 1.5708], [-1.5708, 1.5708], [-3.1416, 3.1416]], home: [0.0, 0.7854, -2.3562]}
controller:
  K: [4, 4, 4]
  dt: 0.001
  duration: 3.0
  integrator: euler
  damping: {sigma_threshold: 0.005, lambda_max: 0.005}
