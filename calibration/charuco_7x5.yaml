# ChArUco board for privreal's calibration: prints on A4 (245 x 175 mm plus margin).
# Print it with `privreal calibrate board calibration/charuco_7x5.yaml --out board.png`, at
# 100 % scale, then measure a square: if it is not 35.0 mm, write the measured sizes here.
squares: [7, 5]        # squares along x (columns) and y (rows)
square_m: 0.035        # chessboard square side, m
marker_m: 0.026        # ArUco marker side, m
dictionary: DICT_5X5_100
legacy_pattern: false  # true for even row counts printed by OpenCV < 4.6 or calib.io
