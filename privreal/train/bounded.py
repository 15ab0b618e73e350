"""A Gaussian policy head whose mean is kept within the env's action clip, and whose std has
a floor per action.

The env clips every action to [-1, 1] (`ControlConfig`). Where the policy's mean lies well
beyond the clip, every sample is clipped to the same action: the outcome no longer depends
on the sample, PPO's gradient on that mean is noise, and the dimension stops exploring. In
stage 3 the push-grasp policy's mean motion lay beyond the clip in 0.37-0.63 of the steps
of its pre-grasp starts, per dimension, and beyond 1.5 (1-5 std) in 0.14-0.53
(`scripts/action_saturation.py`, docs/RESULTS.md section 19). rl_games' bounds loss (as
IsaacGymEnvs trains with it) pulls such a mean back: coef * mean over samples of sum over
the bounded dimensions of relu(|mean| - bound)^2.

The floor (`PPOConfig.min_action_std`) is one value per action: the samples and the entropy
use max(std, floor), so a dimension PPO narrows (the pivot policy's z move to 0.003,
docs/RESULTS.md section 38) keeps exploring. rsl-rl's `std_range` has one floor for all.
"""

import torch
from rsl_rl.modules.distribution import GaussianDistribution
from torch.distributions import Normal

from privreal.errors import BadInput


class BoundedGaussian(GaussianDistribution):
    """rsl-rl's GaussianDistribution plus the bounds loss on the dimensions `bounded_dims`
    and a floor under the std: `std_floor` one value, or one per action (output_dim).

    The loss enters as its gradient, added by a hook on the mean (B, output_dim) to whatever
    gradient PPO's loss sends through it: PPO's loss reaches the mean once, through the
    log-probability, so this is the gradient of PPO's loss plus the bounds loss. Samples,
    log-probabilities and the saved parameters are the Gaussian's.
    """

    def __init__(
        self,
        output_dim: int,
        bound_loss_coef: float,
        bounded_dims: list[int],
        std_floor: float | list[float] = 0.0,
        bound: float = 1.0,
        **gaussian,
    ) -> None:
        super().__init__(output_dim, **gaussian)
        floor = torch.as_tensor(std_floor, dtype=torch.float32).flatten()
        if floor.numel() not in (1, output_dim):
            raise BadInput(f"min_action_std has {floor.numel()} values: give 1 or {output_dim}")
        self.register_buffer("std_floor", floor.expand(output_dim).clone(), persistent=False)
        self.bound_loss_coef = bound_loss_coef
        self.bound = bound
        mask = torch.zeros(output_dim)
        mask[list(bounded_dims)] = 1.0
        self.register_buffer("bounded_mask", mask, persistent=False)  # old checkpoints load

    def bound_loss_grad(self, mean: torch.Tensor) -> torch.Tensor:
        """(B, output_dim): d(bounds loss)/d(mean)."""
        excess = (mean - self.bound).clamp(min=0.0) - (-mean - self.bound).clamp(min=0.0)
        return 2.0 * self.bound_loss_coef * excess * self.bounded_mask / mean.shape[0]

    def update(self, mlp_output: torch.Tensor) -> None:
        super().update(mlp_output)
        self._distribution = Normal(mlp_output, torch.maximum(self.std, self.std_floor))
        if mlp_output.requires_grad and self.bound_loss_coef:
            extra = self.bound_loss_grad(mlp_output.detach())
            mlp_output.register_hook(lambda grad: grad + extra)
