# A leg as built, off its drawing (tests/data/leg_ok.yaml, the paper's): the
# "truth" of the leg-calibration example in README.md, for simulate measurements.
leg: {a: [0.0213, 0.0587, 0.1024], theta_offset: [0.03, -0.05, 0.02], joint_limits: [[-1.5708, 1.5708], [-1.5708, 1.5708], [-3.1416, 3.1416]], home: [0.0, 0.7854, -2.3562]}
controller:
  K: [5, 5, 5]
  dt: 0.001
  duration: 3.0
