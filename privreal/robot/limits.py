"""Franka limits, loaded from the one limits file per robot under robots/."""

import dataclasses
import tomllib
from functools import cache

import numpy as np

from privreal.errors import BadInput
from privreal.paths import ROBOTS_DIR
from privreal.trajectory import CONTROL_RATE_HZ

ROBOTS = ("panda", "fr3")


@dataclasses.dataclass(frozen=True)
class VelocityLimitModel:
    """FR3 position-dependent joint velocity limit (libfranka >= 0.11), arrays of shape (7,)."""

    decel: np.ndarray
    offset: np.ndarray
    vmax: np.ndarray
    q_lo: np.ndarray
    q_hi: np.ndarray


@dataclasses.dataclass(frozen=True)
class RobotLimits:
    """Hard limits of one robot; joint arrays have shape (7,), SI units (rad, s, Nm, m)."""

    name: str
    joint_names: tuple[str, ...]
    q_min: np.ndarray
    q_max: np.ndarray
    dq_max: np.ndarray
    ddq_max: np.ndarray
    dddq_max: np.ndarray
    tau_max: np.ndarray
    dtau_max: np.ndarray
    epsilon: float
    velocity_tolerance_factor: float
    control_rate_hz: int
    cartesian: dict[str, float]
    gripper: dict[str, float]
    velocity_model: VelocityLimitModel | None = None

    @property
    def dq_max_effective(self) -> np.ndarray:
        """Constant velocity limit libfranka enforces, rad/s (Panda: 2.129003 ...)."""
        # libfranka: dq_max - eps - 3e-3 * (ddq_max - eps), e.g. J1 2.175 - 1e-3 - 0.044997.
        return (
            self.dq_max
            - self.epsilon
            - self.velocity_tolerance_factor * (self.ddq_max - self.epsilon)
        )

    @property
    def ddq_max_effective(self) -> np.ndarray:
        return self.ddq_max - self.epsilon

    @property
    def dddq_max_effective(self) -> np.ndarray:
        return self.dddq_max - self.epsilon

    def velocity_bounds(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper joint velocity limits at positions q (..., 7), rad/s.

        Constant for the Panda; position dependent for the FR3 (libfranka >= 0.11).
        """
        q = np.asarray(q, dtype=float)
        if self.velocity_model is None:
            upper = np.broadcast_to(self.dq_max_effective, q.shape)
            return -upper, upper
        m = self.velocity_model
        room_up = np.sqrt(np.maximum(0.0, 2 * m.decel * (m.q_hi - q)))
        room_down = np.sqrt(np.maximum(0.0, 2 * m.decel * (q - m.q_lo)))
        upper = np.minimum(m.vmax, np.maximum(0.0, -m.offset + room_up)) - self.epsilon
        lower = np.maximum(-m.vmax, np.minimum(0.0, m.offset - room_down)) + self.epsilon
        return lower, upper

    def to_dict(self) -> dict:
        """JSON-ready description (written into every artifact's provenance)."""
        out = {}
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if isinstance(value, np.ndarray):
                value = value.tolist()
            elif isinstance(value, VelocityLimitModel):
                value = {k: v.tolist() for k, v in dataclasses.asdict(value).items()}
            elif isinstance(value, tuple):
                value = list(value)
            out[field.name] = value
        return out


@cache
def load_limits(robot: str) -> RobotLimits:
    """Limits of `robot` ('panda' or 'fr3') from robots/<robot>.toml."""
    if robot not in ROBOTS:
        raise BadInput(f"unknown robot {robot!r}; choose one of {', '.join(ROBOTS)}")
    with open(ROBOTS_DIR / f"{robot}.toml", "rb") as f:
        raw = tomllib.load(f)
    joint = raw["joint"]
    arr = lambda key: np.asarray(joint[key], dtype=float)  # noqa: E731
    model = joint.get("velocity_limit_model")
    rate_hz = int(raw["libfranka"]["control_rate_hz"])
    if rate_hz != CONTROL_RATE_HZ:
        # Every trajectory, check and export is sampled on the 1 ms grid.
        raise ValueError(
            f"robots/{robot}.toml: control_rate_hz {rate_hz}, expected {CONTROL_RATE_HZ}"
        )
    return RobotLimits(
        name=raw["name"],
        joint_names=tuple(joint["names"]),
        q_min=arr("q_min"),
        q_max=arr("q_max"),
        dq_max=arr("dq_max"),
        ddq_max=arr("ddq_max"),
        dddq_max=arr("dddq_max"),
        tau_max=arr("tau_max"),
        dtau_max=arr("dtau_max"),
        epsilon=float(raw["libfranka"]["epsilon"]),
        velocity_tolerance_factor=float(raw["libfranka"]["velocity_tolerance_factor"]),
        control_rate_hz=rate_hz,
        cartesian=dict(raw["cartesian"]),
        gripper=dict(raw["gripper"]),
        velocity_model=None
        if model is None
        else VelocityLimitModel(**{k: np.asarray(v, dtype=float) for k, v in model.items()}),
    )


def sim_params() -> dict:
    """Simulation gains from robots/panda.toml [sim]: kp (7,) Nm/rad, armature (7,) kg m^2,
    damping Nm s/rad."""
    with open(ROBOTS_DIR / "panda.toml", "rb") as f:
        return tomllib.load(f)["sim"]
