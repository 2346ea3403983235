# A four-legged robot for `quadtrack walk --robot` and `quadtrack reach
# --robot`: the default robot of `walk` (src/walk/default_robot.cpp), the
# paper's leg (Tables II/III) at four hips. Body frame B: x forward, y left,
# z up, metres. Each hip frame H (the leg's DH frame 0, eq. 9) sits at
# `position` in B, turned by `yaw` [rad] about B's z axis and mounted
# `z_down`: turned by pi about its own x axis, because eq. (9) at the home
# (0, pi/4, -3pi/4) puts the foot 5.76 cm *above* the DH origin. The paper
# gives no hip layout: hips at the corners of a 0.2 m square, each leg
# pointing diagonally outward (an X, the same seen from every 90 degrees).
# docs/commands/walk.md describes every key.
leg: {a: [0.02, 0.06, 0.10], joint_limits: [[-1.5707963267948966, 1.5707963267948966], [-1.5707963267948966, 1.5707963267948966], [-3.141592653589793, 3.141592653589793]], home: [0.0, 0.7853981633974483, -2.356194490192345]}
hips:
  - {name: front_left,  position: [0.10, 0.10, 0.0],   yaw: 0.7853981633974483,  mounting: z_down}
  - {name: front_right, position: [0.10, -0.10, 0.0],  yaw: -0.7853981633974483, mounting: z_down}
  - {name: rear_left,   position: [-0.10, 0.10, 0.0],  yaw: 2.356194490192345,   mounting: z_down}
  - {name: rear_right,  position: [-0.10, -0.10, 0.0], yaw: -2.356194490192345,  mounting: z_down}
body:
  mass: 1.5                  # [kg]; the paper gives none
  com: [0.0, 0.0, 0.0]       # centre of mass in B [m]
  size: [0.26, 0.26, 0.04]   # box for drawings and physics [m]
  standing_height: 0.05757359312880714  # hips above the floor at home [m] (checked)
gait:
  order: auto                # or the four names in swing order
  duty_factor: 0.86          # >= 0.75 (statically stable crab gait)
  swing_height: 0.02         # swing apex above the floor [m]
  cycle_time: 2.2            # one crab step, every leg swings once [s]; the servos allow 1.78-1.79 s (docs/commands/walk.md#servos)
  sway: true                 # shift the CoM into the next support triangle
  min_margin: 0.02           # required static stability margin [m]
servos:                      # each joint's servo (joints 1..3 of every leg); the defaults:
  max_speed: 6.16            # [rad/s] a standard hobby servo (MG996R: 0.17 s/60 deg at 4.8 V)
  max_torque: 0.922          # [N m] (MG996R: 9.4 kgf cm stall at 4.8 V)
controller: {K: [5.0, 5.0, 5.0], dt: 0.001, integrator: rk4}   # rate limit: servos.max_speed
