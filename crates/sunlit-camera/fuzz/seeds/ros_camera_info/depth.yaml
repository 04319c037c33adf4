image_width: 512
image_height: 424
camera_name: ir
camera_matrix:
  rows: 3
  cols: 3
  data: [365.0, 0.0, 255.7, 0.0, 365.36499999999995, 212.2, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.13, -0.1, 0.001, -0.0002, 0.05]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [365.0, 0.0, 255.7, 0.0, 0.0, 365.36499999999995, 212.2, 0.0, 0.0, 0.0, 1.0, 0.0]
