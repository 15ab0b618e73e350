"""The trajectory library file (traj.mcap): ROS 2 messages plus privreal metadata.

Layout (every message is CDR, so rosbags' AnyReader and Foxglove read the file as a ROS 2 bag):
- metadata record "privreal": {"format": "privreal-trajectory-library", "format_version": "2",
  "provenance": JSON (privreal version, checkpoint sha256, seed, randomization, robot, limits,
  table_z_m, table_xy_bounds_m, table_walls_m), "trajectory_ids": JSON list, "crc32"}.
- one metadata record "privreal/trajectory" per trajectory, in file order: {"id": id,
  "trajectory": JSON} with object_pose, start_q, checks, replay_success_rate, info and the
  ordered steps; a gripper step is stored whole, an arm step as {"type": "arm",
  "segment": k, "payload_kg": ..., "gripper": [the actions timed within it, each with its
  "at_s"]} pointing at the k-th message of the arm topic. Version 1 (read too) had no
  "gripper" key: no timed actions.
- topic /privreal/<id>/arm: one trajectory_msgs/msg/JointTrajectory per arm segment (sequence
  k; joints panda_joint1..7; one point per 1 ms tick with positions, velocities,
  accelerations and time_from_start). log_time and header.stamp are the segment's start on
  the trajectory's own clock (arm segments back to back from 0), so tools plot it in order.
  No sensor_msgs/JointState per tick: measured on 10 trajectories x 3 segments x 5 s, it
  would add 19 MB to the 22 MB file and 7 s to the 2 s write, for data JointTrajectory
  already holds (franka_ros2 consumes JointTrajectory).

Floats round-trip bit-exactly: arrays as CDR float64, everything else as JSON (Python writes
the shortest repr that reads back to the same double). checks and info must be JSON values.

Integrity: MCAP CRCs cover chunks (the messages) and the summary, but the Python writer leaves
the data section CRC at 0, so metadata records would go unchecked; each privreal record
therefore carries its own "crc32" (of the JSON of its other fields), and the header lists the
trajectory ids. The reader checks all of these and turns any defect into one-line BadInput.
"""

import json
import re
import struct
import zlib
from functools import cache
from io import BytesIO
from pathlib import Path

import numpy as np
import zstandard
from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import MAGIC_SIZE, StreamReader
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from privreal import __version__
from privreal.errors import BadInput
from privreal.io.atomic import atomic_path
from privreal.trajectory import ARM_DOF, ArmSegment, GripperAction, Library, Step, Trajectory

FORMAT = "privreal-trajectory-library"
FORMAT_VERSION = "2"
READABLE_VERSIONS = ("1", "2")
JOINT_TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"
JOINT_NAMES = [f"panda_joint{i}" for i in range(1, ARM_DOF + 1)]
TICK_NS = 1_000_000  # 1 kHz
_ID_PATTERN = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_MAKE_ONE = "make one with `privreal distill`"
_PARSE_ERRORS = (McapError, ValueError, struct.error, zstandard.ZstdError, EOFError)


def arm_topic(trajectory_id: str) -> str:
    """ROS 2 topic holding a trajectory's arm segments."""
    return f"/privreal/{trajectory_id}/arm"


@cache
def _typestore() -> Typestore:
    """rosbags' ROS 2 Humble types (franka_ros2's distribution): definitions and CDR code."""
    return get_typestore(Stores.ROS2_HUMBLE)


def _msgdef(typename: str) -> str:
    """ROS 2 message definition text of typename, with its dependencies."""
    return _typestore().generate_msgdef(typename, ros_version=2)[0]


def write_library(path: Path | str, library: Library) -> None:
    """Write `library` to `path` atomically (temporary file beside it, then rename).

    Trajectory ids must be unique and match [A-Za-z][A-Za-z0-9_]* (they name ROS topics).
    Raises BadInput when the folder cannot be written, ValueError on a malformed library.
    """
    _check_library(library)
    with atomic_path(Path(path)) as tmp, open(tmp, "wb") as f:
        writer = Writer(f)
        writer.start(profile="ros2", library=f"privreal {__version__}")
        writer.add_metadata(
            "privreal",
            _sealed(
                {
                    "format": FORMAT,
                    "format_version": FORMAT_VERSION,
                    "provenance": _dumps(library.provenance),
                    "trajectory_ids": _dumps([t.id for t in library.trajectories]),
                }
            ),
        )
        schema = writer.register_schema(
            JOINT_TRAJECTORY, SchemaEncoding.ROS2, _msgdef(JOINT_TRAJECTORY).encode()
        )
        for traj in library.trajectories:
            writer.add_metadata(
                "privreal/trajectory",
                _sealed(
                    {
                        "id": traj.id,
                        "trajectory": _dumps(_trajectory_doc(traj)),
                    }
                ),
            )
            channel = writer.register_channel(arm_topic(traj.id), MessageEncoding.CDR, schema)
            start_ns = 0
            for k, seg in enumerate(traj.arm_segments):
                data = _typestore().serialize_cdr(_segment_msg(seg, start_ns), JOINT_TRAJECTORY)
                writer.add_message(
                    channel, log_time=start_ns, data=bytes(data), publish_time=start_ns, sequence=k
                )
                start_ns += (len(seg.q) - 1) * TICK_NS
        writer.finish()


def _check_library(library: Library) -> None:
    ids = [t.id for t in library.trajectories]
    if len(set(ids)) != len(ids):
        raise ValueError(f"trajectory ids must be unique, got {ids}")
    for traj in library.trajectories:
        if not _ID_PATTERN.fullmatch(traj.id):
            raise ValueError(f"trajectory id {traj.id!r} must match {_ID_PATTERN.pattern}")
        for seg in traj.arm_segments:
            shapes = {np.shape(seg.q), np.shape(seg.dq), np.shape(seg.ddq)}
            if len(shapes) != 1 or len(np.shape(seg.q)) != 2 or np.shape(seg.q)[1] != ARM_DOF:
                raise ValueError(f"{traj.id}: q, dq, ddq must share a shape (T, 7), got {shapes}")


def _dumps(value) -> str:
    """JSON keeping key order (so a read library prints like the one written)."""
    return json.dumps(value, default=_json_default)


def _sealed(fields: dict[str, str]) -> dict[str, str]:
    """fields plus "crc32": the CRC-32 of their canonical JSON."""
    return {**fields, "crc32": _crc(fields)}


def _unsealed(record: Metadata) -> dict[str, str]:
    """A record's fields without "crc32"; ValueError if the CRC does not match."""
    fields = dict(record.metadata)
    crc = fields.pop("crc32", None)
    if crc != _crc(fields):
        raise ValueError(f"CRC mismatch in metadata record {record.name!r}")
    return fields


def _crc(fields: dict[str, str]) -> str:
    return str(zlib.crc32(json.dumps(fields, sort_keys=True).encode()))


def _json_default(value):
    if isinstance(value, np.ndarray | np.generic):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON serializable")


def _trajectory_doc(traj: Trajectory) -> dict:
    steps, k = [], 0
    for step in traj.steps:
        if isinstance(step, ArmSegment):
            steps.append(
                {
                    "type": "arm",
                    "segment": k,
                    "payload_kg": step.payload_kg,
                    "gripper": [a.to_dict() for a in step.gripper_actions],
                }
            )
            k += 1
        else:
            steps.append(step.to_dict())
    return {
        "object_pose": list(traj.object_pose),
        "start_q": np.asarray(traj.start_q, dtype=np.float64).tolist(),
        "steps": steps,
        "checks": traj.checks,
        "replay_success_rate": traj.replay_success_rate,
        "info": traj.info,
    }


def _segment_msg(seg: ArmSegment, start_ns: int):
    """The rosbags JointTrajectory message of one segment (one point per 1 ms tick)."""
    types = _typestore().types
    point, duration = (
        types["trajectory_msgs/msg/JointTrajectoryPoint"],
        types["builtin_interfaces/msg/Duration"],
    )
    q, dq, ddq = (np.ascontiguousarray(a, dtype=np.float64) for a in (seg.q, seg.dq, seg.ddq))
    no_effort = np.empty(0)
    points = [
        point(
            positions=q[i],
            velocities=dq[i],
            accelerations=ddq[i],
            effort=no_effort,
            time_from_start=duration(*_sec_nanosec(i * TICK_NS)),
        )
        for i in range(len(q))
    ]
    stamp = types["builtin_interfaces/msg/Time"](*_sec_nanosec(start_ns))
    header = types["std_msgs/msg/Header"](stamp=stamp, frame_id="")
    return types[JOINT_TRAJECTORY](header=header, joint_names=JOINT_NAMES, points=points)


def _sec_nanosec(ns: int) -> tuple[int, int]:
    return ns // 1_000_000_000, ns % 1_000_000_000


def read_library(path: Path | str) -> Library:
    """Read a library written by write_library; raise BadInput (one line) on any defect:
    missing, empty, truncated or corrupt file, or an MCAP without privreal metadata."""
    path = Path(path)
    data = _read_bytes(path)
    metadata, schemas, channels, messages = _read_records(path, data)
    header = next((m.metadata for m in metadata if m.name == "privreal"), None)
    if header is None or header.get("format") != FORMAT:
        raise BadInput(
            f"{path} is not a privreal trajectory library: it has no privreal metadata "
            f"(written by another tool?); {_MAKE_ONE}"
        )
    if header.get("format_version") not in READABLE_VERSIONS:
        raise BadInput(
            f"{path} is trajectory library format version {header.get('format_version')}; "
            f"this privreal reads versions {', '.join(READABLE_VERSIONS)}: upgrade privreal"
        )
    try:
        header = _unsealed(next(m for m in metadata if m.name == "privreal"))
        segments = _decode_segments(schemas, channels, messages)
        docs = [_unsealed(m) for m in metadata if m.name == "privreal/trajectory"]
        ids = [d["id"] for d in docs]
        if ids != json.loads(header["trajectory_ids"]):
            raise ValueError(f"trajectory records {ids} differ from the header's list")
        if set(segments) - {arm_topic(i) for i in ids}:
            raise ValueError("arm messages of an unknown trajectory")
        trajectories = [_trajectory(d["id"], json.loads(d["trajectory"]), segments) for d in docs]
        provenance = json.loads(header["provenance"])
    except (KeyError, TypeError, IndexError, *_PARSE_ERRORS) as exc:
        raise BadInput(
            f"{path} is a damaged privreal trajectory library ({_reason(exc)}); {_MAKE_ONE} again"
        ) from None
    return Library(trajectories=trajectories, provenance=provenance)


def _read_bytes(path: Path) -> bytes:
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise BadInput(f"{path} does not exist; give a trajectory library (.mcap)") from None
    except OSError as exc:
        raise BadInput(f"cannot read {path}: {exc.strerror}") from None
    if not data:
        raise BadInput(f"{path} is empty, not a privreal trajectory library; {_MAKE_ONE}")
    return data


def _read_records(path: Path, data: bytes):
    """All records of one pass over the file, with chunk, data and summary CRCs checked."""
    metadata, schemas, channels, messages = [], {}, {}, []
    footer = None
    try:
        for record in StreamReader(BytesIO(data), validate_crcs=True).records:
            if isinstance(record, Metadata):
                metadata.append(record)
            elif isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message):
                messages.append(record)
            elif isinstance(record, Footer):
                footer = record
        _check_summary_crc(data, footer)
    except _PARSE_ERRORS as exc:
        raise BadInput(
            f"{path} is not a privreal trajectory library: it is not a valid MCAP "
            f"file or is truncated or corrupt ({_reason(exc)}); {_MAKE_ONE}"
        ) from None
    return metadata, schemas, channels, messages


def _check_summary_crc(data: bytes, footer: Footer | None) -> None:
    """The summary CRC covers summary_start .. the footer's summary_offset_start field."""
    if footer is None or footer.summary_start == 0 or footer.summary_crc == 0:
        return
    end = len(data) - MAGIC_SIZE - 4
    if footer.summary_start > end or zlib.crc32(data[footer.summary_start : end]) != (
        footer.summary_crc
    ):
        raise ValueError("summary section CRC mismatch")


def _reason(exc: Exception) -> str:
    text = str(exc).splitlines()[0] if str(exc) else ""
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _decode_segments(schemas, channels, messages) -> dict[str, list[ArmSegment]]:
    """topic -> arm segments in sequence order (payload filled in from the trajectory doc).

    Messages are decoded with the definition stored in the file (rosbags' generated CDR code).
    """
    by_topic = {}
    typestore = get_typestore(Stores.EMPTY)
    for schema in schemas.values():
        if schema.name != JOINT_TRAJECTORY or schema.encoding != SchemaEncoding.ROS2:
            raise ValueError(f"unexpected message type {schema.name} ({schema.encoding})")
        typestore.register(get_types_from_msg(schema.data.decode(), schema.name))
    for msg in messages:
        channel = channels[msg.channel_id]
        if channel.message_encoding != MessageEncoding.CDR or channel.schema_id not in schemas:
            raise ValueError(f"unexpected encoding of {channel.topic}")
        decoded = typestore.deserialize_cdr(msg.data, JOINT_TRAJECTORY)
        by_topic.setdefault(channel.topic, []).append((msg.sequence, _segment(decoded)))
    return {
        topic: [s for _, s in sorted(segs, key=lambda x: x[0])] for topic, segs in by_topic.items()
    }


def _segment(msg) -> ArmSegment:
    if list(msg.joint_names) != JOINT_NAMES:
        raise ValueError(f"unexpected joint names {list(msg.joint_names)}")
    for i, point in enumerate(msg.points):
        t = point.time_from_start
        if t.sec * 1_000_000_000 + t.nanosec != i * TICK_NS:
            raise ValueError(f"point {i} is not on the 1 ms grid")
    arrays = [
        np.array([getattr(p, name) for p in msg.points], dtype=np.float64)
        for name in ("positions", "velocities", "accelerations")
    ]
    if any(a.ndim != 2 or a.shape[1] != ARM_DOF for a in arrays):
        raise ValueError("points must hold 7 positions, velocities and accelerations")
    return ArmSegment(q=arrays[0], dq=arrays[1], ddq=arrays[2])


def _trajectory(traj_id: str, doc: dict, segments: dict[str, list[ArmSegment]]) -> Trajectory:
    arm = segments.get(arm_topic(traj_id), [])
    steps: list[Step] = []
    for step in doc["steps"]:
        if step["type"] == "arm":
            seg = arm[step["segment"]]
            seg.payload_kg = step["payload_kg"]
            seg.gripper_actions = [GripperAction.from_dict(a) for a in step.get("gripper", [])]
            steps.append(seg)
        elif step["type"] == "gripper":
            steps.append(GripperAction.from_dict(step))
        else:
            raise ValueError(f"{traj_id}: unknown step type {step['type']!r}")
    if [s["segment"] for s in doc["steps"] if s["type"] == "arm"] != list(range(len(arm))):
        raise ValueError(f"{traj_id}: steps and arm messages disagree")
    start_q = np.asarray(doc["start_q"], dtype=np.float64)
    if start_q.shape != (ARM_DOF,) or len(doc["object_pose"]) != 3:
        raise ValueError(f"{traj_id}: start_q must hold 7 joints and object_pose x, y, yaw")
    return Trajectory(
        id=traj_id,
        object_pose=tuple(doc["object_pose"]),
        start_q=start_q,
        steps=steps,
        checks=doc["checks"],
        replay_success_rate=doc["replay_success_rate"],
        info=doc["info"],
    )
