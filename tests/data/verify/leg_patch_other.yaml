# leg_patch.yaml with another gain: a certificate for leg_patch.yaml is not one for this.
leg: {a: [0.02, 0.06, 0.10], joint_limits: [[-0.2, 0.2], [0.55, 0.95], [-2.5, -2.1]], home: [0.0, 0.7854, -2.3562]}
controller: {K: [5, 5, 6], dt: 0.001, duration: 3.0, integrator: rk4}
