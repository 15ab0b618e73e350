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

Stages 2 and 3 (those with demo starts), with `pregrasp_demo_advance_steps` set: the demo
starts' step window (those control steps of the scripted rollouts the "demo" starts are drawn
from) moves that many steps earlier each time demo starts begun under the current state in the
window's front half (the trainer feeds only those) succeed above `pregrasp_demo_advance_rate`
over a full window of them; at step 0 it stays. A reverse curriculum along the demonstration,
as Salimans & Chen (2018) moved the start of Montezuma's Revenge back along one. In stage 2 a
promotion is decided first; a move, like a promotion, starts both windows afresh.
"""

import dataclasses
from collections import deque

from privreal.errors import BadInput
from privreal.tasks.config import CURRICULUM_MODES, PrivilegeConfig


@dataclasses.dataclass
class CurriculumState:
    """stage in {1, 2, 3}; delta_r in m; alpha dimensionless; demo_steps the control-step
    window [lo, hi) demo starts are drawn from (None: every step); version counts changes."""

    stage: int
    delta_r: float
    alpha: float
    demo_steps: list[int] | None = None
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
        self._demo_window: deque[bool] = deque(maxlen=cfg.success_window)

    def _initial_state(self) -> CurriculumState:
        c = self.cfg
        steps = None if c.pregrasp_demo_steps is None else list(c.pregrasp_demo_steps)
        if self.mode in ("full", "no-stage2"):
            stage, delta_r, alpha = 1, c.delta_r_start_m, c.alpha_start
        elif self.mode == "no-stage1":
            stage, delta_r, alpha = 2, 0.0, c.alpha_start
        else:
            stage, delta_r, alpha = 3, 0.0, c.alpha_min
        return CurriculumState(stage=stage, delta_r=delta_r, alpha=alpha, demo_steps=steps)

    @property
    def success_rate(self) -> float | None:
        """Rate over the current window, None while the window is empty."""
        return sum(self._window) / len(self._window) if self._window else None

    def record(self, successes: list[bool], versions: list[int], demo: bool = False) -> None:
        """Add finished episodes from ordinary starts (or, `demo`, from demo starts: the
        trainer gives those from the window's front half); those started under an older
        state are ignored."""
        window = self._demo_window if demo else self._window
        for ok, version in zip(successes, versions, strict=True):
            if version == self.state.version:
                window.append(bool(ok))

    def update(self, iteration: int) -> bool:
        """Promote if the window is full and its success rate beats the threshold; else, in
        stages 2 and 3 (where demo starts are drawn), move the demo window if the demo starts
        from its front half succeed above the rate. True if the state changed."""
        if self.state.stage != 3 and self._promote(iteration):
            return True
        return self.state.stage >= 2 and self._advance_demo_steps(iteration)

    def _promote(self, iteration: int) -> bool:
        if len(self._window) < self.cfg.success_window:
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
        self._changed(iteration, rate)
        return True

    def _advance_demo_steps(self, iteration: int) -> bool:
        s, c = self.state, self.cfg
        if not c.pregrasp_demo_advance_steps or s.demo_steps is None or s.demo_steps[0] == 0:
            return False
        if len(self._demo_window) < c.success_window:
            return False
        rate = sum(self._demo_window) / len(self._demo_window)
        if rate <= c.pregrasp_demo_advance_rate:
            return False
        lo, hi = s.demo_steps
        new_lo = max(0, lo - c.pregrasp_demo_advance_steps)
        s.demo_steps = [new_lo, new_lo + hi - lo]
        self._changed(iteration, rate)
        return True

    def _changed(self, iteration: int, rate: float) -> None:
        s = self.state
        s.version += 1
        s.history.append(
            {
                "iteration": iteration,
                "stage": s.stage,
                "delta_r": s.delta_r,
                "alpha": s.alpha,
                "demo_steps": s.demo_steps,
                "success_rate": rate,
            }
        )
        self._window.clear()
        self._demo_window.clear()

    def state_dict(self) -> dict:
        return {
            "mode": self.mode,
            "state": self.state.to_dict(),
            "window": list(self._window),
            "demo_window": list(self._demo_window),
        }

    @classmethod
    def from_state_dict(cls, raw: dict, cfg: PrivilegeConfig) -> "Curriculum":
        cur = cls(raw["mode"], cfg, CurriculumState(**raw["state"]))
        cur._window.extend(raw["window"])
        cur._demo_window.extend(raw["demo_window"])
        return cur
