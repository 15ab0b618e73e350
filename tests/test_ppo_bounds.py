"""The bounds loss on the policy's mean (privreal.train.bounded), the beta head and the PPO
settings."""

import dataclasses

import pytest
import torch
from rsl_rl.models import MLPModel
from rsl_rl.modules.distribution import GaussianDistribution
from tensordict import TensorDict

from privreal.errors import BadInput
from privreal.train import checkpoint
from privreal.train.bounded import BoundedGaussian
from privreal.train.ppo import PPOConfig


def _actor(ppo: PPOConfig, obs: TensorDict) -> MLPModel:
    """The actor (9 actions) that `ppo.runner_cfg()` describes, for observations like `obs`."""
    cfg = ppo.runner_cfg()["actor"]
    kwargs = {k: v for k, v in cfg.items() if k != "class_name"}
    return MLPModel(obs, {"actor": ["policy"]}, "actor", 9, **kwargs)


def test_the_hook_adds_the_bounds_loss_gradient_to_the_log_probability_gradient():
    """coef 0.5, dims 0 and 1 bounded at 1, a batch of two: d/dmean of coef * mean over the
    batch of relu(|mean| - 1)^2 is 0.5 * excess; dim 2 (not bounded) and means inside the
    bound get only the log-probability's gradient."""
    mean = torch.tensor([[2.0, -1.5, 3.0], [0.5, 0.2, -4.0]])
    actions = torch.tensor([[1.0, -1.0, 1.0], [0.0, 0.0, 0.0]])
    grads = []
    for dist in (
        GaussianDistribution(3, init_std=0.4),
        BoundedGaussian(3, bound_loss_coef=0.5, bounded_dims=[0, 1], init_std=0.4),
    ):
        m = mean.clone().requires_grad_(True)
        dist.update(m)
        dist.log_prob(actions).sum().backward()
        grads.append(m.grad)
    expected = torch.tensor([[0.5 * 1.0, 0.5 * -0.5, 0.0], [0.0, 0.0, 0.0]])
    torch.testing.assert_close(grads[1] - grads[0], expected)


def test_no_gradient_no_hook_and_the_samples_are_the_gaussians():
    dist = BoundedGaussian(2, bound_loss_coef=1.0, bounded_dims=[0, 1], init_std=0.3)
    with torch.inference_mode():
        dist.update(torch.tensor([[5.0, -5.0]]))
        torch.manual_seed(0)
        sample = dist.sample()
    torch.manual_seed(0)
    plain = torch.normal(torch.tensor([[5.0, -5.0]]), 0.3)
    torch.testing.assert_close(sample, plain)


def test_a_plain_gaussian_actor_loads_into_a_bounded_one_and_acts_the_same():
    """Branching a checkpoint onto the bounds loss keeps its weights and its policy."""
    obs = TensorDict({"policy": torch.randn(4, 5)}, batch_size=[4])
    actors = [_actor(PPOConfig(action_bound_loss=b), obs) for b in (0.0, 0.1)]
    assert isinstance(actors[1].distribution, BoundedGaussian)
    actors[1].load_state_dict(actors[0].state_dict(), strict=True)
    with torch.inference_mode():
        torch.testing.assert_close(actors[1](obs), actors[0](obs))


@pytest.mark.parametrize("bound_loss", [0.0, 0.1])
def test_the_std_floor_clamps_the_std_and_stops_its_gradient_below_the_floor(bound_loss):
    """Floor 0.2, std parameters 0.05 (the first action) and 0.3 (the other eight): the
    samples' and the entropy's std is max(param, 0.2) = 0.2 and 0.3; PPO's loss
    (log-probability and entropy) reaches only the parameters above the floor."""
    obs = TensorDict({"policy": torch.randn(4, 5)}, batch_size=[4])
    dist = _actor(PPOConfig(min_action_std=0.2, action_bound_loss=bound_loss), obs).distribution
    with torch.no_grad():
        dist.std_param.copy_(torch.tensor([0.05] + [0.3] * 8))
    dist.update(torch.zeros(4, 9))
    torch.testing.assert_close(dist.std, torch.tensor([[0.2] + [0.3] * 8] * 4))
    (dist.log_prob(torch.full((4, 9), 0.5)).sum() + dist.entropy.sum()).backward()
    assert dist.std_param.grad[0] == 0.0 and torch.all(dist.std_param.grad[1:] != 0.0)


def test_a_floor_per_action_floors_only_its_own_actions_std():
    """Floor 0.3 on the z move (action 2) alone, every std parameter 0.05: the z move's std is
    0.3 and gets no gradient, the other eight keep 0.05 and their gradient; a floor of the
    wrong length (5 values for 9 actions) is refused."""
    obs = TensorDict({"policy": torch.randn(4, 5)}, batch_size=[4])
    floor = (0.0, 0.0, 0.3) + (0.0,) * 6
    dist = _actor(PPOConfig(min_action_std=floor, action_bound_loss=0.0), obs).distribution
    with torch.no_grad():
        dist.std_param.fill_(0.05)
    dist.update(torch.zeros(4, 9))
    torch.testing.assert_close(dist.std, torch.tensor([[0.05, 0.05, 0.3] + [0.05] * 6] * 4))
    (dist.log_prob(torch.full((4, 9), 0.5)).sum() + dist.entropy.sum()).backward()
    assert dist.std_param.grad[2] == 0.0 and torch.all(dist.std_param.grad[[0, 1, 3]] != 0.0)
    with pytest.raises(BadInput, match="5 values: give 1 or 9"):
        _actor(PPOConfig(min_action_std=(0.1,) * 5), obs)


def test_a_per_action_floor_set_as_json_loads_back_as_a_tuple():
    """`branch_checkpoint.py --ppo min_action_std=[...]` stores a JSON list in the checkpoint."""
    raw = {**dataclasses.asdict(PPOConfig()), "min_action_std": [0.0, 0.0, 0.3] + [0.0] * 6}
    ppo = checkpoint.ppo_config_of({"infos": {"ppo": raw}})
    assert ppo.min_action_std == (0.0, 0.0, 0.3) + (0.0,) * 6


@pytest.mark.parametrize(
    "field",
    [
        {"gamma": 1.0},
        {"gamma": 0.0},
        {"action_bound_loss": -0.1},
        {"min_action_std": -0.1},
        {"min_action_std": (0.3, -0.1)},
    ],
)
def test_ppo_config_refuses_a_discount_outside_0_1_and_a_negative_bounds_loss_or_floor(field):
    with pytest.raises(BadInput, match="must be in"):
        PPOConfig(**field)


def test_a_beta_head_keeps_samples_and_means_inside_the_clip_and_its_gradient_alive():
    """Raw outputs of +-50 (a Gaussian mean there is clipped on every sample): alpha =
    softplus(50) + 1 = 51 and beta = softplus(-50) + 1 = 1, so the mean on [-1, 1] is
    2 x 51/52 - 1 = 50/52; every sample lies within [-1, 1], and the log-probability of an
    action well inside still has a finite, nonzero gradient at those raw outputs."""
    obs = TensorDict({"policy": torch.randn(64, 5)}, batch_size=[64])
    actor = _actor(PPOConfig(action_distribution="beta", action_bound_loss=0.0), obs)
    last = actor.mlp[-2]  # Linear(64, 2 x 9): alpha's raw outputs, then beta's
    with torch.no_grad():
        last.weight.zero_()
        last.bias.copy_(torch.cat([torch.full((9,), 50.0), torch.full((9,), -50.0)]))
    with torch.inference_mode():
        mean = actor(obs)
        actor(obs, stochastic_output=True)
        samples = actor.distribution.sample()
    torch.testing.assert_close(mean, torch.full((64, 9), 50.0 / 52.0))
    assert torch.all(samples >= -1.0) and torch.all(samples <= 1.0)
    raw = torch.cat([torch.full((1, 1, 9), 50.0), torch.full((1, 1, 9), -50.0)], dim=1)
    raw.requires_grad_(True)
    actor.distribution.update(raw)
    actor.distribution.log_prob(torch.full((1, 9), 0.5)).sum().backward()
    assert torch.all(torch.isfinite(raw.grad)) and torch.all(raw.grad[0, 0] != 0)


@pytest.mark.parametrize(
    ("field", "message"),
    [
        ({"action_distribution": "tanh"}, "give gaussian or beta"),
        ({"action_distribution": "beta", "action_bound_loss": 0.1}, "bounded already"),
        (
            {"action_distribution": "beta", "action_bound_loss": 0.0, "min_action_std": 0.1},
            "has none",
        ),
    ],
)
def test_ppo_config_refuses_an_unknown_head_and_a_bound_or_floor_on_a_beta_head(field, message):
    with pytest.raises(BadInput, match=message):
        PPOConfig(**field)
