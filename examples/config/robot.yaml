# A four-legged robot for `quadtrack reach --robot`: the paper's leg (Tables
# II/III) at four hips. Body frame B: x forward, y left, z up, metres. Each
# hip frame sits at `position` in B, turned by `yaw` [rad] about B's z axis;
# the leg's eq. (9) is in its hip frame. The paper gives no hip layout: these
# hips at the corners of a 0.2 m square, each leg pointing diagonally outward,
# are an example.
leg: {a: [0.02, 0.06, 0.10], joint_limits: [[-1.5708, 1.5708], [-1.5708, 1.5708], [-3.1416, 3.1416]], home: [0.0, 0.7854, -2.3562]}
hips:
  - {name: front_left,  position: [0.10, 0.10, 0.0],   yaw: 0.7854}
  - {name: front_right, position: [0.10, -0.10, 0.0],  yaw: -0.7854}
  - {name: rear_left,   position: [-0.10, 0.10, 0.0],  yaw: 2.3562}
  - {name: rear_right,  position: [-0.10, -0.10, 0.0], yaw: -2.3562}
