parameters: {namespace: privreal_eye_on_base, move_group_namespace: /, move_group: panda_arm,
  eye_on_hand: false, robot_base_frame: panda_link0, robot_effector_frame: panda_hand,
  tracking_base_frame: camera_color_optical_frame, tracking_marker_frame: charuco_board}
transformation: {x: 1.0998014301267671, y: 0.04999724645778344, z: 0.6500754801929951,
  qx: -0.6409499170528881, qy: -0.6406597242005471, qz: 0.2989413143480906, qw: 0.2989521904803691}
privreal:
  mode: eye-to-hand
  residual: {reprojection_rms_px: 0.09810838845473954, fixed_frame_rms_mm: 0.1523206850715493,
    fixed_frame_rms_deg: 0.038204838743946354}
  rotation_spread_deg: [91.62254183800636, 75.5525391082378]
  images_used: [pose_00.png, pose_01.png, pose_02.png, pose_03.png, pose_04.png, pose_05.png,
    pose_06.png, pose_07.png, pose_08.png, pose_09.png, pose_10.png, pose_11.png,
    pose_12.png, pose_13.png, pose_14.png]
  images_rejected: {}
  T_fixed: {x: 0.08752710304996987, y: -0.12244321332949716, z: 0.012052601884797573,
    qx: -0.00010067309007018799, qy: -4.984986867617617e-05, qz: 0.7072355260444183,
    qw: 0.7069780039581108}
