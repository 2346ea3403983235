# The built-in palette's obstacle and goal classes, with the robot's pose from
# an ArUco marker (OpenCV's aruco module) instead of its two discs: the
# 4x4-bit dictionary of 50 markers, marker id 3, a 0.3 m black square.
palette:
  - {name: red, role: obstacle, hue: [344, 8], saturation: [150, 255], value: [120, 255]}
  - {name: green, role: goal, hue: [100, 170], saturation: [120, 255], value: [80, 255]}
detection: {min_area_px: 150}
robot_marker: {type: aruco, dictionary: DICT_4X4_50, id: 3, side_m: 0.3}
