image_width: 640
image_height: 480
camera_name: camera
camera_matrix:
  rows: 3
  cols: 3
  data: [611.8556318532607, 0.0, 323.58540041568017, 0.0, 610.4220332751942, 237.79267087372202,
    0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.1245647224171145, 0.11412614272802367, 0.0005161607627588805, -0.0006270841614902957,
    -0.14008573973827815]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [611.8556318532607, 0.0, 323.58540041568017, 0.0, 0.0, 610.4220332751942,
    237.79267087372202, 0.0, 0.0, 0.0, 1.0, 0.0]
privreal: {rms_px: 0.048448407277366864, images_used: 15}
