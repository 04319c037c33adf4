image_width: 1920
image_height: 1080
camera_name: rgb
camera_matrix:
  rows: 3
  cols: 3
  data: [1066.0, 0.0, 959.7, 0.0, 1067.0659999999998, 540.2, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.07, -0.1, 0.001, -0.0002, 0.05]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [1066.0, 0.0, 959.7, 0.0, 0.0, 1067.0659999999998, 540.2, 0.0, 0.0, 0.0, 1.0, 0.0]
