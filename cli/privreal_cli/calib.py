"""Commands of the real-robot handoff: calibrate {intrinsics, handeye, board}, locate, select.

Heavy imports (OpenCV, the library reader) happen inside the commands so `--help` stays fast.
"""

from pathlib import Path
from typing import Annotated

import typer

from privreal.errors import BadInput, CheckFailed
from privreal_cli.common import command, emit_json, log, parse_floats

calibrate = typer.Typer(
    help="Calibrate the camera: intrinsics, hand-eye, and print the board.",
    no_args_is_help=True,
)

JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON object on stdout.")]
BoardOpt = Annotated[Path, typer.Option("--board", help="Board YAML (see calibration/).")]
CameraOpt = Annotated[Path, typer.Option("--camera", help="camera.yaml from calibrate intrinsics.")]
HandEyeOpt = Annotated[Path, typer.Option("--handeye", help="handeye.yaml from calibrate handeye.")]
MarkerIdOpt = Annotated[int, typer.Option("--marker-id", help="ArUco id of the box's marker.")]
MarkerSizeOpt = Annotated[
    float, typer.Option("--marker-m", help="Printed marker side (black square), m.")
]
TableZOpt = Annotated[
    float | None,
    typer.Option(
        "--table-z",
        help="Table top height in the robot base frame, m (default 0, as in the simulation; "
        "select uses the library's table_z_m).",
    ),
]
MarkerHeightOpt = Annotated[
    float,
    typer.Option(
        "--marker-height-m",
        help="Marker height above the table, m: the box height (0.06 for the sim's box).",
    ),
]
DictionaryOpt = Annotated[
    str, typer.Option("--dictionary", help="ArUco dictionary of the box's marker.")
]
GripperPoseOpt = Annotated[
    str | None,
    typer.Option(
        "--gripper-pose",
        help="Eye-in-hand only: base->gripper pose at capture time, x,y,z,qx,qy,qz,qw.",
    ),
]


def register(app: typer.Typer) -> None:
    """Add this area's commands to the app."""
    app.add_typer(calibrate, name="calibrate")
    app.command("locate")(locate)
    app.command("select")(select)


# --- calibrate intrinsics ---------------------------------------------------------------


@calibrate.command("intrinsics")
@command
def intrinsics(
    images: Annotated[list[Path], typer.Argument(help="Board images (files, folders, globs).")],
    board: BoardOpt,
    out: Annotated[Path, typer.Option("--out", help="camera.yaml to write.")],
    json_out: JsonOpt = False,
) -> None:
    """Calibrate the camera from ChArUco images; writes a ROS camera_info YAML."""
    from privreal.calib.board import load_board
    from privreal.calib.camera import write_camera
    from privreal.calib.files import expand_images, read_images
    from privreal.calib.intrinsics import calibrate_intrinsics

    spec = load_board(board)
    result = calibrate_intrinsics(read_images(expand_images(images)), spec)
    for name, why in result.rejected.items():
        log(f"skipped {name}: {why}")
    summary = result.summary()
    extra = {k: summary[k] for k in ("rms_px", "images_used")}
    write_camera(out, result.camera, dict(extra, per_view_rms_px=result.per_view_rms_px))
    if json_out:
        emit_json(dict(summary, out=str(out)))
    else:
        log(
            f"fx {summary['fx']:.2f} fy {summary['fy']:.2f} cx {summary['cx']:.2f} "
            f"cy {summary['cy']:.2f} px, RMS {result.rms_px:.3f} px from "
            f"{len(result.used)} images; wrote {out}"
        )


# --- calibrate handeye ------------------------------------------------------------------


@calibrate.command("handeye")
@command
def handeye(
    mode: Annotated[str, typer.Option("--mode", help="eye-to-hand or eye-in-hand.")],
    poses: Annotated[Path, typer.Option("--poses", help="poses.json: base->gripper per image.")],
    images: Annotated[
        list[Path], typer.Option("--images", help="Board images: files, folders or globs.")
    ],
    camera: CameraOpt,
    board: BoardOpt,
    out: Annotated[Path, typer.Option("--out", help="handeye.yaml to write (easy_handeye).")],
    more_images: Annotated[
        list[Path] | None, typer.Argument(help="More images (so `--images *.png` works).")
    ] = None,
    camera_frame: Annotated[
        str, typer.Option(help="Camera TF frame written to the YAML.")
    ] = "camera_color_optical_frame",
    min_rotation_deg: Annotated[
        float, typer.Option(help="Least rotation about each of two axes the poses must span.")
    ] = 20.0,
    max_residual_px: Annotated[
        float, typer.Option(help="Fail (exit 1) above this reprojection RMS.")
    ] = 2.0,
    json_out: JsonOpt = False,
) -> None:
    """Camera pose from robot poses and board images: camera-to-base (eye-to-hand) or
    camera-to-gripper (eye-in-hand). Refuses degenerate pose sets."""
    from privreal.calib.board import load_board
    from privreal.calib.camera import read_camera
    from privreal.calib.files import expand_images, read_images
    from privreal.calib.geometry import to_xyz_quat
    from privreal.calib.handeye import MODES, calibrate_handeye, collect_views
    from privreal.calib.handeye_files import read_poses, write_handeye

    if mode not in MODES:
        raise BadInput(f"--mode must be one of {', '.join(MODES)}, got {mode!r}")
    spec, cam = load_board(board), read_camera(camera)
    robot_poses, frames = read_poses(poses)
    frames.camera = camera_frame
    images_by_name = read_images(expand_images(list(images) + list(more_images or [])))
    views, rejected = collect_views(images_by_name, robot_poses, cam, spec)
    for name, why in rejected.items():
        log(f"skipped {name}: {why}")
    result = calibrate_handeye(views, cam, mode, rejected, min_rotation_deg)
    if result.reprojection_rms_px > max_residual_px:
        raise CheckFailed(
            f"reprojection RMS {result.reprojection_rms_px:.2f} px exceeds {max_residual_px:g} "
            "px: check --mode, that poses.json holds base->gripper poses, and the board file"
        )
    write_handeye(out, result, frames)
    xyz, quat = to_xyz_quat(result.T)
    parent = frames.gripper if mode == "eye-in-hand" else frames.base
    res = result.residual()
    if json_out:
        emit_json(
            {
                "mode": mode,
                "frame": parent,
                "child_frame": frames.camera,
                **dict(zip(("x", "y", "z", "qx", "qy", "qz", "qw"), [*xyz, *quat], strict=True)),
                "residual": res,
                "rotation_spread_deg": list(result.rotation_deg),
                "images_used": len(result.used),
                "images_rejected": rejected,
                "out": str(out),
            }
        )
    else:
        log(
            f"{parent} -> {frames.camera}: xyz {xyz.round(4).tolist()} m, quat xyzw "
            f"{quat.round(5).tolist()}; reprojection RMS {res['reprojection_rms_px']:.3f} px, "
            f"spread {res['fixed_frame_rms_mm']:.2f} mm / {res['fixed_frame_rms_deg']:.3f} deg "
            f"over {len(result.used)} views; wrote {out}"
        )


# --- calibrate board --------------------------------------------------------------------


@calibrate.command("board")
@command
def board_image(
    board: Annotated[Path, typer.Argument(help="Board YAML.")],
    out: Annotated[Path, typer.Option("--out", help="PNG to print.")],
    dpi: Annotated[int, typer.Option(help="Printer resolution, dots per inch.")] = 300,
    json_out: JsonOpt = False,
) -> None:
    """Render the board for printing at 100 % scale, with a one-square white margin."""
    import cv2

    from privreal.calib.board import load_board, render_board
    from privreal.io.atomic import atomic_path

    if not 50 <= dpi <= 2400:
        raise BadInput(f"--dpi must be within 50..2400, got {dpi}")
    spec = load_board(board)
    square_px = round(spec.square_m * dpi / 0.0254)
    image = render_board(spec, square_px, margin_px=square_px)
    if out.suffix.lower() != ".png":
        raise BadInput(f"--out must be a .png file, got {out}")
    with atomic_path(out) as tmp:
        ok, data = cv2.imencode(".png", image)
        tmp.write_bytes(data.tobytes())
    printed_mm = square_px / dpi * 25.4
    if json_out:
        emit_json(
            {
                "out": str(out),
                "dpi": dpi,
                "square_mm": printed_mm,
                "width_px": image.shape[1],
                "height_px": image.shape[0],
            }
        )
    else:
        log(f"wrote {out}: print at {dpi} dpi, 100 % scale; squares measure {printed_mm:.2f} mm")


# --- locate -----------------------------------------------------------------------------


@command
def locate(
    image: Annotated[Path, typer.Argument(help="Camera image of the box on the table.")],
    camera: CameraOpt,
    handeye: HandEyeOpt,
    marker_id: MarkerIdOpt,
    marker_m: MarkerSizeOpt,
    table_z: TableZOpt = None,
    marker_height_m: MarkerHeightOpt = 0.06,
    dictionary: DictionaryOpt = "DICT_4X4_50",
    gripper_pose: GripperPoseOpt = None,
    json_out: JsonOpt = False,
) -> None:
    """Locate the box on the table: x, y, yaw in the robot base frame.

    The marker on the box's top face is intersected with the plane z = table-z +
    marker-height-m."""
    box = _locate(
        image,
        camera,
        handeye,
        marker_id,
        marker_m,
        table_z,
        marker_height_m,
        dictionary,
        gripper_pose,
    )
    if json_out:
        emit_json(box.summary())
    else:
        typer.echo(f"{box.x:.4f},{box.y:.4f},{box.yaw:.4f}")


def _locate(
    image, camera, handeye, marker_id, marker_m, table_z, marker_height_m, dictionary, gripper_pose
):
    from privreal.calib.camera import read_camera
    from privreal.calib.files import read_gray
    from privreal.calib.handeye_files import read_handeye, read_pose
    from privreal.calib.locate import detect_marker, locate_on_plane

    if not 0 < marker_m < 1:
        raise BadInput(f"--marker-m is the marker side in metres, got {marker_m}")
    cam, he = read_camera(camera), read_handeye(handeye)
    if he.eye_on_hand:
        if gripper_pose is None:
            raise BadInput(
                "the hand-eye file is eye-in-hand: give --gripper-pose x,y,z,qx,qy,"
                "qz,qw (base->gripper when the image was taken)"
            )
        values = parse_floats(gripper_pose, 7, "--gripper-pose")
        pose = dict(zip(("x", "y", "z", "qx", "qy", "qz", "qw"), values, strict=True))
        T_base_cam = read_pose(pose, "--gripper-pose") @ he.T
    else:
        T_base_cam = he.T
    gray = read_gray(image)
    if gray.shape[::-1] != cam.size:
        raise BadInput(
            f"image {image} is {gray.shape[1]}x{gray.shape[0]} but the camera was "
            f"calibrated at {cam.width}x{cam.height}"
        )
    corners = detect_marker(gray, marker_id, dictionary)
    plane_z = (0.0 if table_z is None else table_z) + marker_height_m
    box = locate_on_plane(corners, cam, T_base_cam, marker_m, plane_z)
    for warning in box.warnings:
        log(f"warning: {warning}")
    return box


# --- select -----------------------------------------------------------------------------


@command
def select(
    library: Annotated[Path, typer.Argument(help="Trajectory library (.mcap) made by distill.")],
    object_pose: Annotated[
        str | None, typer.Option(help="Measured box pose x,y,yaw (m, m, rad).")
    ] = None,
    image: Annotated[
        Path | None, typer.Option(help="Or: locate the box in this image (needs --camera ...).")
    ] = None,
    camera: Annotated[Path | None, typer.Option(help="With --image: camera.yaml.")] = None,
    handeye: Annotated[Path | None, typer.Option(help="With --image: handeye.yaml.")] = None,
    marker_id: Annotated[int | None, typer.Option(help="With --image: marker id.")] = None,
    marker_m: Annotated[float | None, typer.Option(help="With --image: marker side, m.")] = None,
    table_z: TableZOpt = None,
    marker_height_m: MarkerHeightOpt = 0.06,
    dictionary: DictionaryOpt = "DICT_4X4_50",
    gripper_pose: GripperPoseOpt = None,
    max_distance_m: Annotated[
        float, typer.Option(help="Largest x-y distance to a trajectory's initial box pose, m.")
    ] = 0.02,
    max_yaw_deg: Annotated[float, typer.Option(help="Largest yaw difference, deg.")] = 10.0,
    yaw_weight_m_per_rad: Annotated[
        float, typer.Option(help="Weight of yaw in the distance: m per rad (ranks ties).")
    ] = 0.1,
    json_out: JsonOpt = False,
) -> None:
    """Pick the most robust trajectory whose initial box pose is close to the measured one.

    Exit 1 when none is close enough, with the `privreal distill` command that makes one."""
    from privreal.calib.select import distill_command, select_trajectory
    from privreal.io.library import read_library

    if (object_pose is None) == (image is None):
        raise BadInput(
            "give either --object-pose x,y,yaw or --image with --camera, "
            "--handeye, --marker-id and --marker-m"
        )
    if max_distance_m <= 0 or max_yaw_deg <= 0 or yaw_weight_m_per_rad < 0:
        raise BadInput(
            "--max-distance-m and --max-yaw-deg must be positive, "
            "--yaw-weight-m-per-rad not negative"
        )
    pose = None if object_pose is None else tuple(parse_floats(object_pose, 3, "--object-pose"))
    needed = {
        "--camera": camera,
        "--handeye": handeye,
        "--marker-id": marker_id,
        "--marker-m": marker_m,
    }
    missing = [name for name, value in needed.items() if value is None]
    if image is not None and missing:
        raise BadInput(f"--image also needs {', '.join(missing)}")
    lib = read_library(library)
    if pose is None:
        if table_z is None:
            table_z = float(lib.provenance.get("table_z_m", 0.0))
        box = _locate(
            image,
            camera,
            handeye,
            marker_id,
            marker_m,
            table_z,
            marker_height_m,
            dictionary,
            gripper_pose,
        )
        pose = (box.x, box.y, box.yaw)
    sel = select_trajectory(lib, pose, max_distance_m, max_yaw_deg, yaw_weight_m_per_rad)
    report = {
        "object_pose": list(pose),
        "trajectory": sel.chosen.trajectory.id if sel.chosen else None,
        "match": sel.chosen.summary() if sel.chosen else None,
        "nearest": sel.nearest.summary() if sel.nearest else None,
        "candidates": sel.candidates,
        "max_distance_m": max_distance_m,
        "max_yaw_deg": max_yaw_deg,
    }
    if sel.chosen is None:
        cmd = distill_command(lib, pose, max_distance_m, max_yaw_deg)
        if json_out:
            emit_json(dict(report, distill_command=cmd))
        near = sel.nearest
        nearest = (
            f"nearest {near.trajectory.id} at {near.position_m * 1e3:.1f} mm, "
            f"{near.yaw_deg:+.1f} deg"
            if near
            else "the library is empty"
        )
        raise CheckFailed(
            f"no trajectory starts within {max_distance_m * 1e3:g} mm and "
            f"{max_yaw_deg:g} deg of the box ({nearest}); make one with: {cmd}"
        )
    m = sel.chosen
    if json_out:
        emit_json(report)
    else:
        rate = m.trajectory.replay_success_rate
        log(
            f"{sel.candidates} close trajectories; chose {m.trajectory.id} (replay success "
            f"{'not measured' if rate is None else f'{rate:.2f}'}) at {m.position_m * 1e3:.1f} "
            f"mm, {m.yaw_deg:+.1f} deg, distance {m.distance:.4f}"
        )
        typer.echo(m.trajectory.id)
