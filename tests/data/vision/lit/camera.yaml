# The lit corpus's ceiling camera (tests/data/vision/lit/README.md): 960 x 720,
# f = 800 px, 4 m above the floor, tilted 0.3 rad, looking at (2, 1.5) m.
camera:
  image_size: [960, 720]
  H_image_floor: [[213.690847, 37.8505092, 52.1183062], [-1.36965255e-14, -175.768649, 665.719995], [0, 0.078937454, 1]]
