"""The privileged-action curriculum (paper's Algorithm 1) as a small serializable state machine.

Stage 1 (constraint relaxation): the robot collides with a virtual table Delta_R below the
real one; each promotion lowers Delta_R by 0.1 m. At Delta_R = 0, stage 2 (virtual force):
each promotion sets alpha = max(alpha * 0.9, alpha_min); when alpha reaches alpha_min, stage 3
(no privileges). Literal reading of "while alpha > alpha_min": the promotion that lands on the
floor ends stage 2.

Success rate: over the finished episodes that *started* under the current curriculum state
(episodes begun before a change do not count for the next decision), evaluated once per PPO
iteration; a promotion needs at least `window` such episodes (the last `window` are used) and a
rate above `threshold`. The window is cleared after every change, so one success streak can
trigger at most one step.
"""

import dataclasses
from collections import deque

from privreal.errors import BadInput
from privreal.tasks.config import CURRICULUM_MODES, PrivilegeConfig


@dataclasses.dataclass
class CurriculumState:
    """stage in {1, 2, 3}; delta_r in m; alpha dimensionless; version counts changes."""

    stage: int
    delta_r: float
    alpha: float
    version: int = 0
    history: list[dict] = dataclasses.field(default_factory=list)  # one entry per change

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


class Curriculum:
    """Decides the privileges from the success of finished episodes."""

    def __init__(self, mode: str, cfg: PrivilegeConfig, state: CurriculumState | None = None):
        if mode not in CURRICULUM_MODES:
            raise BadInput(
                f"unknown curriculum mode {mode!r}; choose one of {', '.join(CURRICULUM_MODES)}"
            )
        self.mode = mode
        self.cfg = cfg
        self.state = state or self._initial_state()
        self._window: deque[bool] = deque(maxlen=cfg.success_window)

    def _initial_state(self) -> CurriculumState:
        c = self.cfg
        if self.mode in ("full", "no-stage2"):
            return CurriculumState(stage=1, delta_r=c.delta_r_start_m, alpha=c.alpha_start)
        if self.mode == "no-stage1":
            return CurriculumState(stage=2, delta_r=0.0, alpha=c.alpha_start)
        return CurriculumState(stage=3, delta_r=0.0, alpha=c.alpha_min)

    @property
    def success_rate(self) -> float | None:
        """Rate over the current window, None while the window is empty."""
        return sum(self._window) / len(self._window) if self._window else None

    def record(self, successes: list[bool], versions: list[int]) -> None:
        """Add finished episodes; those started under an older state are ignored."""
        for ok, version in zip(successes, versions, strict=True):
            if version == self.state.version:
                self._window.append(bool(ok))

    def update(self, iteration: int) -> bool:
        """Promote if the window is full and its success rate beats the threshold."""
        if self.state.stage == 3 or len(self._window) < self.cfg.success_window:
            return False
        rate = self.success_rate
        if rate is None or rate <= self.cfg.success_threshold:
            return False
        s, c = self.state, self.cfg
        if s.stage == 1:
            # Integer steps avoid 0.3 - 3 * 0.1 = 5.6e-17 > 0.
            steps_left = round(s.delta_r / c.delta_r_step_m) - 1
            s.delta_r = max(0.0, steps_left * c.delta_r_step_m)
            if steps_left <= 0:
                s.delta_r = 0.0
                s.stage = 2 if self.mode == "full" else 3
                if s.stage == 3:
                    s.alpha = c.alpha_min
        else:
            s.alpha = max(s.alpha * c.alpha_decay, c.alpha_min)
            if s.alpha <= c.alpha_min:
                s.stage = 3
        s.version += 1
        s.history.append(
            {
                "iteration": iteration,
                "stage": s.stage,
                "delta_r": s.delta_r,
                "alpha": s.alpha,
                "success_rate": rate,
            }
        )
        self._window.clear()
        return True

    def state_dict(self) -> dict:
        return {"mode": self.mode, "state": self.state.to_dict(), "window": list(self._window)}

    @classmethod
    def from_state_dict(cls, raw: dict, cfg: PrivilegeConfig) -> "Curriculum":
        cur = cls(raw["mode"], cfg, CurriculumState(**raw["state"]))
        cur._window.extend(raw["window"])
        return cur
