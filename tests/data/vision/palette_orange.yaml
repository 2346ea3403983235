# The built-in palette with an orange obstacle class first (so that render
# draws obstacles orange); orange's hue range stops at 15 degrees, where red's
# (344-8) is 7 degrees away.
palette:
  - {name: orange, role: obstacle, hue: [15, 40], saturation: [150, 255], value: [120, 255]}
  - {name: red, role: obstacle, hue: [344, 8], saturation: [150, 255], value: [120, 255]}
  - {name: green, role: goal, hue: [100, 170], saturation: [120, 255], value: [80, 255]}
  - {name: blue, role: robot, hue: [190, 250], saturation: [120, 255], value: [80, 255]}
  - {name: yellow, role: heading, hue: [45, 68], saturation: [120, 255], value: [120, 255]}
