"""checkpoint.pt: rsl-rl runner state plus everything needed to rebuild the environment.

`infos` holds: privreal version, task, resolved task config, observation/action layout,
curriculum state, PPO config, seed, iteration, env steps and RNG states.
"""

import dataclasses
import hashlib
import pickle
import zipfile
from pathlib import Path

import numpy as np
import torch
from rsl_rl.models import MLPModel
from tensordict import TensorDict

from privreal import __version__
from privreal.errors import BadInput
from privreal.io.atomic import atomic_path
from privreal.tasks.config import FORCE_ACTIONS, TaskConfig, from_dict
from privreal.tasks.env import CRITIC_EXTRAS, OBS_LAYOUT
from privreal.train.ppo import PPOConfig

FORMAT = "privreal-checkpoint/1"


def layout() -> dict:
    """Observation and action layout of this version; a checkpoint must match it."""
    return {
        "policy": [list(x) for x in OBS_LAYOUT],
        "critic_extras": [list(x) for x in CRITIC_EXTRAS],
        "num_actions": 9,
    }


def save(path: Path, saved: dict) -> None:
    """torch.save atomically (a kill mid-write leaves the previous checkpoint intact)."""
    with atomic_path(Path(path)) as tmp:
        torch.save(saved, tmp)


def sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def provenance(path: Path, ckpt: dict) -> dict:
    """What an artifact made from checkpoint `path` (loaded as `ckpt`) records of it."""
    return {
        "checkpoint": str(path),
        "checkpoint_sha256": sha256(path),
        "checkpoint_iteration": ckpt["infos"]["iteration"],
        "training_seed": ckpt["infos"]["seed"],
    }


def load(path: Path, task: str | None = None) -> dict:
    """Read and validate a privreal checkpoint; BadInput (one line) for anything else."""
    path = Path(path)
    if not path.is_file():
        raise BadInput(f"checkpoint {path} does not exist")
    try:
        raw = torch.load(path, weights_only=False, map_location="cpu")
    except (
        RuntimeError,
        EOFError,
        pickle.UnpicklingError,
        zipfile.BadZipFile,
        OSError,
        ValueError,
        AttributeError,
        ModuleNotFoundError,
    ) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise BadInput(f"{path} is not a readable checkpoint ({reason[:120]})") from None
    infos = raw.get("infos") if isinstance(raw, dict) else None
    if not isinstance(infos, dict) or infos.get("format") != FORMAT:
        raise BadInput(f"{path} is not a privreal checkpoint; make one with `privreal train`")
    if task is not None and infos["task"] != task:
        raise BadInput(f"{path} was trained on task {infos['task']!r}, not {task!r}")
    if infos.get("layout") != layout():
        raise BadInput(
            f"{path} has an observation/action layout that this privreal "
            f"{__version__} does not use; retrain it with this version"
        )
    return raw


def task_config_of(ckpt: dict) -> TaskConfig:
    return from_dict(ckpt["infos"]["task_config"])


def ppo_config_of(ckpt: dict) -> PPOConfig:
    raw = dict(ckpt["infos"]["ppo"])
    raw["hidden_dims"] = tuple(raw["hidden_dims"])
    if isinstance(raw.get("min_action_std"), list):  # a per-action floor, stored as JSON
        raw["min_action_std"] = tuple(raw["min_action_std"])
    return PPOConfig(**raw)


def policy_from_checkpoint(ckpt: dict):
    """Deterministic policy (mean action, unclipped): obs (N, 60) np -> action (N, 9) np."""
    ppo = ppo_config_of(ckpt)
    dim = sum(size for _, size in OBS_LAYOUT)
    dummy = TensorDict({"policy": torch.zeros(1, dim)}, batch_size=[1])
    cfg = ppo.runner_cfg()["actor"]
    actor = MLPModel(
        dummy,
        {"actor": ["policy"]},
        "actor",
        9,
        **{k: v for k, v in cfg.items() if k != "class_name"},
    )
    actor.load_state_dict(ckpt["actor_state_dict"])
    actor.eval()
    return policy_fn(actor)


def zero_force_outputs(actor_state: dict[str, torch.Tensor]) -> str:
    """Zero, in place, the actor's output rows for the virtual force (`FORCE_ACTIONS`): the
    force's mean is then 0 N wherever the policy is (a Gaussian head's std is kept; a Beta
    head, whose MLP outputs (2, actions), gets alpha = beta). Returns the layer's name.

    The trainer does this when a promotion switches the force on. While the force is off its
    outputs get no gradient and drift with the shared layers; switched on as they were, in
    stage 1, they took ordinary success to 0 at once (docs/RESULTS.md, section 23).
    """
    weights = [k for k in actor_state if k.startswith("mlp.") and k.endswith(".weight")]
    last = max(weights, key=lambda k: int(k.split(".")[1])).removesuffix(".weight")
    num_actions = layout()["num_actions"]
    for key in (f"{last}.weight", f"{last}.bias"):
        param = actor_state[key]
        param.view(-1, num_actions, *param.shape[1:])[:, FORCE_ACTIONS] = 0.0
    return last


def policy_fn(actor: MLPModel):
    """Wrap an rsl-rl actor: obs (N, 60) np -> deterministic action (N, 9) np."""

    def act(obs: np.ndarray) -> np.ndarray:
        with torch.inference_mode():
            td = TensorDict(
                {"policy": torch.tensor(obs, dtype=torch.float32)}, batch_size=[len(obs)]
            )
            return actor(td).numpy().astype(float)

    return act


def infos_for(
    task_cfg: TaskConfig,
    ppo: PPOConfig,
    curriculum_state: dict,
    seed: int,
    iteration: int,
    env_steps: int,
    rng: dict,
) -> dict:
    return {
        "format": FORMAT,
        "version": __version__,
        "task": task_cfg.task,
        "task_config": task_cfg.to_dict(),
        "layout": layout(),
        "ppo": dataclasses.asdict(ppo),
        "curriculum": curriculum_state,
        "seed": seed,
        "iteration": iteration,
        "env_steps": env_steps,
        "rng": rng,
    }
