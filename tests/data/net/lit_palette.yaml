# sim and serve's palette for a world with obstacles under the lit arena
# (`sim --renderer mujoco`, docs/commands/serve.md): the built-in palette's
# classes and marker, the obstacle class a ball (the lit arena draws obstacles
# as balls, whose silhouette a tilted camera sees a radius or more beyond the
# contact point; a ball class fits the ball, not the silhouette's disc) whose
# value reaches down to 50 as the lit corpus's red does (the side away from
# the lamp is darker than the built-in class's 120).
palette:
  - {name: red, role: obstacle, hue: [344, 8], saturation: [150, 255], value: [50, 255], shape: ball}
  - {name: green, role: goal, hue: [100, 170], saturation: [120, 255], value: [80, 255]}
  - {name: blue, role: robot, hue: [190, 250], saturation: [120, 255], value: [80, 255]}
  - {name: yellow, role: heading, hue: [45, 68], saturation: [120, 255], value: [120, 255]}
detection:
  min_area_px: 150
robot_marker:
  type: discs
  heading_offset_m: 0.3
