leg: {a: [0.02, 0.06, 0.10], joint_limits: [[-1.5708, 1.5708], [-1.5708, 1.5708], [-3.1416, 3.1416]], home: [0.0, 0.7854, -2.3562]}
controller: {K: [5, 5, 5], dt: 0.001, duration: 3.0, integrator: euler}
