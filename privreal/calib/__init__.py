"""Camera and hand-eye calibration, box localisation and trajectory selection for the real robot.

Frames: `base` is the robot base (panda_link0), `gripper` the flange/hand frame whose poses the
robot reports, `cam` the camera's optical frame (x right, y down, z forward), `board` the
ChArUco board (origin at its top-left corner, x along the rows, y down the board, z into it).
A transform named T_a_b is a 4x4 homogeneous matrix that maps points in frame b to frame a.
Lengths are metres, angles radians unless a name says otherwise (`_deg`, `_px`).
"""
