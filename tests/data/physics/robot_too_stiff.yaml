# examples/config/robot_physics.yaml with every value within its range but a
# servo MuJoCo cannot integrate: kp 1e6 N m/rad unsaturated (max_torque 1e4 N m)
# on links of grams at a 1 ms step. walk --physics reaches the divergence guard
# (tests/physics/physics_cli_test.cpp).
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
  duty_factor: 0.85          # >= 0.75 (statically stable crab gait)
  swing_height: 0.02         # swing apex above the floor [m]
  cycle_time: 2.0            # one crab step, every leg swings once [s]
  sway: true                 # shift the CoM into the next support triangle
  min_margin: 0.02           # required static stability margin [m]
servos:                      # each joint's servo (joints 1..3 of every leg); the defaults:
  max_speed: 6.16            # [rad/s] a standard hobby servo (MG996R: 0.17 s/60 deg at 4.8 V)
  max_torque: 1.0e4          # [N m] the range's largest: the servo never saturates
controller: {K: [5.0, 5.0, 5.0], dt: 0.001, integrator: rk4}   # rate limit: servos.max_speed
physics:
  link_masses: [0.03, 0.05, 0.06]
  foot_mass: 0.005
  friction: 0.9
  kp: 1.0e6                  # within the range, but with the torque below too stiff for MuJoCo at 1 ms
  kv: 0.25
