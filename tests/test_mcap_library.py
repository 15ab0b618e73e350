"""The trajectory library file: exact round trip, third-party readers, and every kind of bad file.

The sample trajectories come from scripts/regen_golden.py (analytic septic moves), so these
tests do not depend on the retimer.
"""

import dataclasses
import importlib.util
import io
import json
import random
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer as PlainWriter
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

from privreal.errors import BadInput
from privreal.io.library import JOINT_NAMES, arm_topic, read_library, write_library
from privreal.trajectory import GripperAction, Library, Trajectory

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("regen_golden", ROOT / "scripts/regen_golden.py")
golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(golden)


def sample_library() -> Library:
    """Three trajectories: the golden one, a variant with odd values, and a lone segment."""
    base = golden.golden_library()
    first = base.trajectories[0]
    odd_seg = dataclasses.replace(
        first.steps[0],
        payload_kg=0.123456789012345678,
        gripper_actions=[
            GripperAction("move", 0.0123, 0.1, at_s=0.0),
            GripperAction("grasp", 0.031, 0.05, 20.0, at_s=0.201),
        ],
    )
    odd_seg.q = odd_seg.q.copy()
    odd_seg.q[5, 2] = -0.0  # signed zero and subnormal must survive bit for bit
    odd_seg.dq = odd_seg.dq.copy()
    odd_seg.dq[7, 1] = 5e-324
    odd = Trajectory(
        id="traj_001",
        object_pose=(0.1 + 0.2, -1e-17, np.pi),
        start_q=first.start_q,
        steps=[
            GripperAction("move", 0.08, 0.1),
            odd_seg,
            GripperAction("grasp", 0.031, 0.02, 70.0),
        ],
        checks={"velocity": {"ok": True, "worst": 0.93, "limit": [2.1, 2.2], "at": {"i": 3}}},
        replay_success_rate=None,
        info={"seed": 7, "note": "ünïcode", "events": [{"t": 0.25, "kind": "contact"}]},
    )
    lone = Trajectory(
        id="t2",
        object_pose=(0.4, 0.1, 0.0),
        start_q=first.start_q,
        steps=[first.steps[2]],
        replay_success_rate=0.25,
    )
    return Library(trajectories=[first, odd, lone], provenance=base.provenance)


def assert_same_library(a: Library, b: Library, bit_exact: bool = True) -> None:
    """Equal in every field; arrays float64 and equal bit for bit, or (bit_exact False: `a`
    computed on another CPU) to 1e-9 relative."""
    assert a.provenance == b.provenance
    assert [t.id for t in a.trajectories] == [t.id for t in b.trajectories]
    for ta, tb in zip(a.trajectories, b.trajectories, strict=True):
        assert ta.object_pose == tb.object_pose and isinstance(tb.object_pose, tuple)
        assert tb.start_q.dtype == np.float64
        assert_arrays(ta.start_q, tb.start_q, bit_exact, "start_q")
        assert (ta.checks, ta.replay_success_rate, ta.info) == (
            tb.checks,
            tb.replay_success_rate,
            tb.info,
        )
        assert len(ta.steps) == len(tb.steps)
        for sa, sb in zip(ta.steps, tb.steps, strict=True):
            assert type(sa) is type(sb)
            if isinstance(sa, GripperAction):
                assert sa == sb
                continue
            assert sa.payload_kg == sb.payload_kg
            assert sa.gripper_actions == sb.gripper_actions
            for name in ("q", "dq", "ddq"):
                xa, xb = getattr(sa, name), getattr(sb, name)
                assert xb.dtype == np.float64 and xb.shape == xa.shape
                assert_arrays(xa, xb, bit_exact, name)


def assert_arrays(a: np.ndarray, b: np.ndarray, bit_exact: bool, name: str) -> None:
    if bit_exact:
        assert a.tobytes() == b.tobytes(), name
    else:
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12, err_msg=name)


@pytest.fixture(scope="module")
def library_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("lib") / "traj.mcap"
    write_library(path, sample_library())
    return path


def test_round_trip_is_exact(library_file):
    assert_same_library(sample_library(), read_library(library_file))


def test_committed_golden_library_still_reads():
    """Files written by an earlier privreal keep reading (and the golden file is current: its
    last float digits differ between CPUs, measured on two machines)."""
    assert_same_library(
        golden.golden_library(), read_library(ROOT / "tests/golden/traj.mcap"), bit_exact=False
    )


def test_a_format_1_library_still_reads():
    """Format 1 had no gripper actions timed within arm segments; its files read as they
    were written (tests/golden/traj_format1.mcap: the golden trajectory of that version,
    whose approach did not narrow the fingers)."""
    want = golden.golden_library()
    want.trajectories[0].steps[0].gripper_actions = []
    got = read_library(ROOT / "tests/golden/traj_format1.mcap")
    assert_same_library(want, got, bit_exact=False)


def test_mcap_reader_with_crc_validation_reads_it(library_file):
    lib = sample_library()
    with open(library_file, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert {s.name for s in summary.schemas.values()} == {"trajectory_msgs/msg/JointTrajectory"}
        assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
        assert "privreal" in {m.name for m in reader.iter_metadata()}
        seen = {}
        for _, channel, message, decoded in reader.iter_decoded_messages():
            seen.setdefault(channel.topic, []).append((message.sequence, decoded))
    for traj in lib.trajectories:
        msgs = [m for _, m in sorted(seen[arm_topic(traj.id)], key=lambda x: x[0])]
        assert len(msgs) == len(traj.arm_segments)
        for seg, msg in zip(traj.arm_segments, msgs, strict=True):
            assert list(msg.joint_names) == JOINT_NAMES
            assert np.array_equal(np.array([p.positions for p in msg.points]), seg.q)
            last = msg.points[-1].time_from_start
            assert last.sec * 10**9 + last.nanosec == (len(seg.q) - 1) * 10**6


def test_rosbags_reads_it_as_a_ros2_bag(library_file):
    lib = sample_library()
    with AnyReader([library_file]) as reader:
        assert {c.msgtype for c in reader.connections} == {"trajectory_msgs/msg/JointTrajectory"}
        got = {}
        for connection, timestamp, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            got.setdefault(connection.topic, []).append((timestamp, msg))
    for traj in lib.trajectories:
        msgs = got[arm_topic(traj.id)]
        starts = np.cumsum([0] + [(len(s.q) - 1) * 10**6 for s in traj.arm_segments[:-1]])
        assert [t for t, _ in msgs] == starts.tolist()  # segments back to back, 1 ms ticks
        for seg, (_, msg) in zip(traj.arm_segments, msgs, strict=True):
            for name, field in (("q", "positions"), ("dq", "velocities"), ("ddq", "accelerations")):
                got_arr = np.stack([getattr(p, field) for p in msg.points])
                assert got_arr.tobytes() == getattr(seg, name).tobytes()


def test_write_is_atomic_and_refuses_bad_libraries(tmp_path, library_file):
    target = tmp_path / "traj.mcap"
    target.write_bytes(library_file.read_bytes())
    lib = sample_library()
    bad_provenance = Library(lib.trajectories, provenance={"seed": {1, 2}})  # not JSON
    with pytest.raises(TypeError):
        write_library(target, bad_provenance)
    for traj_id in ("9lives", "has space", "a/b"):
        bad = dataclasses.replace(lib.trajectories[0], id=traj_id)
        with pytest.raises(ValueError, match="must match"):
            write_library(target, Library([bad], lib.provenance))
    with pytest.raises(ValueError, match="unique"):
        write_library(target, Library(lib.trajectories[:1] * 2, lib.provenance))
    seg = lib.trajectories[0].steps[0]
    short = dataclasses.replace(seg, dq=seg.dq[:-1])
    with pytest.raises(ValueError, match="shape"):
        write_library(target, Library([Trajectory("a", (0, 0, 0), seg.q[0], [short])], {}))
    assert target.read_bytes() == library_file.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["traj.mcap"]
    with pytest.raises(BadInput, match="cannot create output folder"):
        write_library(target / "sub" / "x.mcap", lib)


def test_empty_library_round_trips(tmp_path):
    write_library(tmp_path / "e.mcap", Library([], {"robot": "fr3"}))
    lib = read_library(tmp_path / "e.mcap")
    assert lib.trajectories == [] and lib.provenance == {"robot": "fr3"}


# --- bad files ---------------------------------------------------------------------------


def other_tool_mcap(path: Path) -> None:
    """A valid MCAP from another tool: a JSON channel, no privreal metadata."""
    with open(path, "wb") as f:
        writer = PlainWriter(f)
        writer.start(profile="", library="other-tool")
        schema = writer.register_schema("Pose", "jsonschema", b'{"type": "object"}')
        channel = writer.register_channel("/pose", "json", schema)
        writer.add_message(channel, log_time=0, publish_time=0, data=json.dumps({"x": 1}).encode())
        writer.add_metadata("info", {"robot": "ur5"})
        writer.finish()


def first_chunk(data: bytes) -> tuple[int, int]:
    """(start, end) byte offsets of the first chunk record, from the summary's chunk index."""
    index = make_reader(io.BytesIO(data)).get_summary().chunk_indexes[0]
    return index.chunk_start_offset, index.chunk_start_offset + index.chunk_length


def bad_files(src: Path, folder: Path) -> dict[str, Path]:
    data = src.read_bytes()
    files = {
        "missing": folder / "missing.mcap",
        "empty": folder / "empty.mcap",
        "text": folder / "notes.mcap",
        "other_tool": folder / "other.mcap",
    }
    files["empty"].write_bytes(b"")
    files["text"].write_text("hello, not an mcap\n")
    other_tool_mcap(files["other_tool"])
    cuts = {
        "4": 4,
        "8": 8,
        "100": 100,
        "half": len(data) // 2,
        "tail30": len(data) - 30,
        "tail1": len(data) - 1,
    }
    for label, n in cuts.items():
        files[f"truncated_{label}"] = folder / f"trunc_{label}.mcap"
        files[f"truncated_{label}"].write_bytes(data[:n])
    start, end = first_chunk(data)
    meta = data.index(b'"privreal_version')  # inside the provenance metadata record
    flips = {"chunk_middle": (start + end) // 2, "chunk_end": end - 20, "metadata": meta + 5}
    for label, pos in flips.items():
        flipped = bytearray(data)
        flipped[pos] ^= 0x10
        files[f"bitflip_{label}"] = folder / f"flip_{label}.mcap"
        files[f"bitflip_{label}"].write_bytes(bytes(flipped))
    return files


BAD_KINDS = (
    ["missing", "empty", "text", "other_tool"]
    + [f"truncated_{n}" for n in ("4", "8", "100", "half", "tail30", "tail1")]
    + [f"bitflip_{where}" for where in ("chunk_middle", "chunk_end", "metadata")]
)


@pytest.fixture(scope="module")
def bad(tmp_path_factory, library_file) -> dict[str, Path]:
    return bad_files(library_file, tmp_path_factory.mktemp("bad"))


@pytest.mark.parametrize("kind", BAD_KINDS)
def test_bad_file_is_one_line_bad_input(bad, kind):
    path = bad[kind]
    with pytest.raises(BadInput) as info:
        read_library(path)
    message = str(info.value)
    assert "\n" not in message and str(path) in message
    if kind == "other_tool":
        assert "is not a privreal trajectory library" in message
        assert "privreal distill" in message


def test_random_bit_flips_are_caught_or_harmless(library_file, tmp_path):
    """Every flipped bit either raises BadInput or leaves the library identical (a bit the
    format does not use, e.g. the writer's library name)."""
    data = library_file.read_bytes()
    original = read_library(library_file)
    rng = random.Random(1234)
    path = tmp_path / "flip.mcap"
    caught = 0
    for _ in range(150):
        flipped = bytearray(data)
        flipped[rng.randrange(len(data))] ^= 1 << rng.randrange(8)
        path.write_bytes(bytes(flipped))
        try:
            lib = read_library(path)
        except BadInput:
            caught += 1
            continue
        assert_same_library(original, lib)
    assert caught > 100


def test_segments_must_be_on_the_1ms_grid(tmp_path, monkeypatch):
    """A JointTrajectory whose 5th point is 1 ns off the 1 kHz grid is refused."""
    import privreal.io.library as library_module

    calls = {"n": 0}
    sec_nanosec = library_module._sec_nanosec

    def skewed(ns: int) -> tuple[int, int]:
        calls["n"] += 1
        return sec_nanosec(ns + (calls["n"] == 5))

    monkeypatch.setattr(library_module, "_sec_nanosec", skewed)
    write_library(tmp_path / "g.mcap", golden.golden_library())
    with pytest.raises(BadInput, match="1 ms grid"):
        read_library(tmp_path / "g.mcap")
