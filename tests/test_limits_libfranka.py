"""libfranka's own limitRate accepts retimed streams unchanged (a fixed point), changes a bad
one; and the limits file agrees with the Pinocchio model's URDF limits."""

import numpy as np
import pytest
from libfranka_ref import limit_with

import privreal.robot.limits as limits_module
from privreal.paths import ROBOTS_DIR
from privreal.retime import retime_path
from privreal.retime.samples import random_smooth_path
from privreal.robot.limits import load_limits
from privreal.robot.pinocchio_model import load_panda


@pytest.mark.parametrize("robot", ["panda", "fr3"])
@pytest.mark.parametrize("safety", [0.5, 0.8, 1.0])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_retimed_stream_is_a_limitrate_fixed_point(robot, safety, seed):
    limits = load_limits(robot)
    q = retime_path(random_smooth_path(seed), limits, safety=safety).q
    assert np.max(np.abs(limit_with(q, limits) - q)) <= 1e-9


@pytest.mark.parametrize("robot", ["panda", "fr3"])
def test_limitrate_changes_a_bad_stream(robot):
    # A 0.1 rad step of joint 1 after 10 ms at rest: 100 rad/s in one tick.
    limits = load_limits(robot)
    q = np.repeat(random_smooth_path(0)[:1], 50, axis=0)
    q[10:, 0] += 0.1
    out = limit_with(q, limits)
    assert np.max(np.abs(out - q)) > 0.05
    np.testing.assert_array_equal(out[:10], q[:10])


def test_limits_file_agrees_with_the_urdf():
    model = load_panda().model
    limits = load_limits("panda")
    np.testing.assert_array_equal(model.lowerPositionLimit, limits.q_min)
    np.testing.assert_array_equal(model.upperPositionLimit, limits.q_max)
    np.testing.assert_array_equal(model.velocityLimit, limits.dq_max)
    np.testing.assert_array_equal(model.effortLimit, limits.tau_max)
    assert [model.names[i] for i in range(1, model.njoints)] == list(limits.joint_names)


def test_limits_file_at_another_control_rate_is_refused(tmp_path, monkeypatch):
    # Every stream is sampled on the 1 ms grid, so a 500 Hz limits file cannot describe it.
    text = (ROBOTS_DIR / "panda.toml").read_text()
    assert "control_rate_hz = 1000" in text
    (tmp_path / "panda.toml").write_text(
        text.replace("control_rate_hz = 1000", "control_rate_hz = 500")
    )
    monkeypatch.setattr(limits_module, "ROBOTS_DIR", tmp_path)
    with pytest.raises(ValueError, match="control_rate_hz 500, expected 1000"):
        limits_module.load_limits.__wrapped__("panda")
