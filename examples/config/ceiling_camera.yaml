# A ceiling camera over the paper's 10 m x 10 m arena (docs/formats.md#camera): 1280 x 960
# pixels, tilted, so that the floor origin is near the bottom-left corner.
# H_image_floor maps floor metres (x, y, 1) to image pixels.
camera:
  image_size: [1280, 960]
  H_image_floor: [[116.84, 7.92, 90.0], [3.85, -85.49, 900.0], [0.00665, 0.01278, 1.0]]
