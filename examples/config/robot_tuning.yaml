# The default robot (examples/config/robot.yaml, whose comments say what each
# key is) as the gait tuning of docs/commands/tune.md starts from it, with two
# keys of its own:
# - gait.gentle_start: the body waits duty_factor / 2 of a cycle at the start,
#   so that no first swing from standing is longer than a crab step (without
#   it the first cycle's last swing, 1 + duty / 2 steps, sets the peak joint
#   speed of every walk with a long stride: docs/commands/walk.md#the-gait);
# - physics.friction_cone: elliptic, MuJoCo's isotropic friction: its default
#   pyramid holds only 1/sqrt(2) of the friction along the floor's diagonals,
#   so a body that yaws on a long walk slips more and more
#   (docs/commands/physics.md, "The friction cone").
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
  gentle_start: true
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
physics:
  friction_cone: elliptic   # MuJoCo's default: pyramidal
