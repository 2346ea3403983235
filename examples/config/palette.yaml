# The built-in palette of quadtrack detect / run --image, as a file to start
# from. Hue in degrees (a range wraps through 0 when the first is larger),
# saturation and value 0-255 as in OpenCV's HSV.
palette:
  - {name: red, role: obstacle, hue: [344, 8], saturation: [150, 255], value: [120, 255]}
  - {name: green, role: goal, hue: [100, 170], saturation: [120, 255], value: [80, 255]}
  - {name: blue, role: robot, hue: [190, 250], saturation: [120, 255], value: [80, 255]}
  - {name: yellow, role: heading, hue: [45, 68], saturation: [120, 255], value: [120, 255]}
detection: {min_area_px: 150}
# The robot's pose: its blue disc at the body centre, the yellow one this far
# ahead along the body's +x axis. Or an ArUco marker:
#   robot_marker: {type: aruco, dictionary: DICT_4X4_50, id: 0, side_m: 0.2}
robot_marker: {type: discs, heading_offset_m: 0.3}
