# The lit corpus's palette (tests/data/vision/lit/README.md): red and orange
# balls (obstacles), a green goal disc, the robot's blue and yellow marker discs.
palette:
  - {name: red, role: obstacle, hue: [344, 10], saturation: [120, 255], value: [50, 255], shape: ball}
  - {name: orange, role: obstacle, hue: [15, 40], saturation: [120, 255], value: [80, 255], shape: ball}
  - {name: green, role: goal, hue: [90, 170], saturation: [100, 255], value: [50, 255]}
  - {name: blue, role: robot, hue: [190, 250], saturation: [100, 255], value: [50, 255]}
  - {name: yellow, role: heading, hue: [45, 70], saturation: [100, 255], value: [80, 255]}
detection:
  min_area_px: 150
robot_marker:
  type: discs
  heading_offset_m: 0.2
