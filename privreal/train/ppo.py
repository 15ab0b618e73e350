"""PPO settings for rsl-rl 5.x (nested dicts with class names)."""

import dataclasses

from privreal.errors import BadInput


@dataclasses.dataclass(frozen=True)
class PPOConfig:
    num_steps_per_env: int = 24
    hidden_dims: tuple[int, ...] = (256, 128, 64)
    learning_rate: float = 1e-3
    # "adaptive": rsl-rl rescales the rate at every mini-batch to keep the KL from the
    # rollout's policy near 0.01, between 1e-5 and 1e-2; the rate an update ends on (saved,
    # logged) is its lowest. The push-grasp run's updates held KL 0.014-0.024 at a few 1e-5
    # (docs/RESULTS.md, section 7). "fixed": learning_rate throughout, also after a resume
    # from an adaptive run.
    schedule: str = "adaptive"
    num_learning_epochs: int = 5
    num_mini_batches: int = 4
    # 0.006 doubled every action std (0.5 -> 1.0) in 6M steps. Under pivot-grasp's sparse
    # return (3-4 an episode) 0.001 still grew the stds by a quarter in 7M steps and its
    # learned re-grasp came apart; 0 kept them (docs/RESULTS.md, section 32).
    entropy_coef: float = 0.001
    # 100 steps (4 s) at 25 Hz. The scripted stage-3 solution lifts about 270 steps in;
    # 0.995 in stage 3 changed no success in 11.9M steps (docs/RESULTS.md, section 17).
    gamma: float = 0.99
    lam: float = 0.95
    init_std: float = 0.5  # absolute pose targets: std 1 clips a third of samples to the box faces
    # rl_games' bounds loss on the mean TCP moves (the first six actions), beyond the env's
    # clip at 1 (privreal.train.bounded): 0 leaves rsl-rl's plain Gaussian. Not the gripper,
    # whose action is its sign: at its std of 1.12 a mean at 1 would flip it on a fifth of
    # the samples. 0.1 is the shipped policy's (docs/RESULTS.md, section 23); a beta head
    # needs none.
    action_bound_loss: float = 0.1
    # "gaussian" (rsl-rl's, state-independent std from init_std) or "beta": rsl-rl's Beta
    # head, its samples within the env's clip [-1, 1] by construction, so no mean lies beyond
    # the clip (docs/RESULTS.md, sections 19-20); init_std and the bounds loss do not apply.
    # The head's shape differs, so a Gaussian checkpoint cannot resume as a Beta one.
    action_distribution: str = "gaussian"
    # A floor under the std (the env's action units, where 1 is a 2 cm TCP move): one value
    # for every action, or one per action (9, in the action's order: e.g. the z move's alone,
    # (0, 0, 0.3, 0, 0, 0, 0, 0, 0)). The samples and the entropy use max(std, floor), so
    # the parameter gets no gradient while below it. 0 leaves rsl-rl's 1e-6. A Gaussian's
    # only; the deterministic policy (play, distill) uses the mean and is not affected.
    min_action_std: float | tuple[float, ...] = 0.0

    def __post_init__(self):
        if not 0.0 < self.gamma < 1.0 or self.action_bound_loss < 0.0 or min(self._floors()) < 0.0:
            raise BadInput(
                f"gamma {self.gamma} must be in (0, 1), action_bound_loss "
                f"{self.action_bound_loss} and min_action_std {self.min_action_std} >= 0"
            )
        if self.action_distribution not in ("gaussian", "beta"):
            raise BadInput(
                f"action_distribution {self.action_distribution!r}: give gaussian or beta"
            )
        if self.action_distribution == "beta" and self.action_bound_loss:
            raise BadInput(
                "action_bound_loss bounds a Gaussian mean; a beta head is bounded already: "
                "set it to 0"
            )
        if self.action_distribution == "beta" and any(self._floors()):
            raise BadInput(
                "min_action_std floors a Gaussian's std; a beta head has none: set it to 0"
            )

    def _floors(self) -> tuple[float, ...]:
        floor = self.min_action_std
        return floor if isinstance(floor, tuple) else (floor,)

    def runner_cfg(self) -> dict:
        """The dict OnPolicyRunner takes."""
        model = {
            "class_name": "MLPModel",
            "hidden_dims": list(self.hidden_dims),
            "activation": "elu",
            "obs_normalization": True,
        }
        return {
            "num_steps_per_env": self.num_steps_per_env,
            "save_interval": 10**9,  # privreal saves its own checkpoints
            "obs_groups": {"actor": ["policy"], "critic": ["critic"]},
            "algorithm": {
                "class_name": "PPO",
                "learning_rate": self.learning_rate,
                "num_learning_epochs": self.num_learning_epochs,
                "num_mini_batches": self.num_mini_batches,
                "entropy_coef": self.entropy_coef,
                "gamma": self.gamma,
                "lam": self.lam,
                "schedule": self.schedule,
                "desired_kl": 0.01,
                "max_grad_norm": 1.0,
                "clip_param": 0.2,
            },
            "actor": {
                **model,
                "distribution_cfg": self._distribution_cfg(),
            },
            "critic": dict(model),
        }

    def _distribution_cfg(self) -> dict:
        if self.action_distribution == "beta":
            return {"class_name": "BetaDistribution", "action_range": (-1.0, 1.0)}
        if not self.action_bound_loss and not any(self._floors()):
            return {"class_name": "GaussianDistribution", "init_std": self.init_std}
        return {
            "class_name": "privreal.train.bounded:BoundedGaussian",
            "init_std": self.init_std,
            "std_floor": list(self._floors()),
            "bound_loss_coef": self.action_bound_loss,
            "bounded_dims": list(range(6)),
        }
