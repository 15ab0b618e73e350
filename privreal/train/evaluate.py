"""Evaluate a policy with every privilege off (stage-3 physics), as `privreal play` does."""

from collections.abc import Callable

import numpy as np

from privreal.tasks.config import TaskConfig
from privreal.tasks.env import BoxEnv

Policy = Callable[[np.ndarray], np.ndarray]


def evaluate(
    policy: Policy,
    cfg: TaskConfig,
    episodes: int,
    seed: int,
    nthread: int = 2,
    max_envs: int = 128,
    frames: Callable[[BoxEnv], None] | None = None,
) -> dict:
    """Run `episodes` episodes (each env one at a time, in rounds); no privileges. An
    episode runs to its time limit or its end (the box fell, the reflex) and counts as a
    success if a success was seen in it.

    Returns episodes, success_rate, mean_return, mean_episode_steps, reflex_rate (the share
    of episodes the reflex ended, `ControlConfig.reflex_force_n`). `frames`, if given, is
    called after every control step (for video of environment 0).
    """
    num_envs = min(episodes, max_envs)
    env = BoxEnv(cfg, num_envs, seed=seed, nthread=nthread)
    successes, returns, lengths, reflexes = [], [], [], []
    while len(successes) < episodes:
        env.reset(np.arange(num_envs))
        ret = np.zeros(num_envs)
        active = np.ones(num_envs, dtype=bool)
        succ = np.zeros(num_envs, dtype=bool)
        reflex = np.zeros(num_envs, dtype=bool)
        length = np.zeros(num_envs, dtype=int)
        obs, _ = env.observe()
        while active.any():
            r = env.step(policy(obs))
            if frames is not None:
                frames(env)
            ret[active] += r.reward[active]
            length[active] += 1
            done = (r.terminated | r.truncated) & active
            succ[done] = r.episode_success[done]
            reflex[done] = r.reflex[done]
            active &= ~done
            obs = r.obs
        take = min(num_envs, episodes - len(successes))
        successes += succ[:take].tolist()
        returns += ret[:take].tolist()
        lengths += length[:take].tolist()
        reflexes += reflex[:take].tolist()
    return {
        "episodes": episodes,
        "success_rate": float(np.mean(successes)),
        "mean_return": float(np.mean(returns)),
        "mean_episode_steps": float(np.mean(lengths)),
        "reflex_rate": float(np.mean(reflexes)),
    }
