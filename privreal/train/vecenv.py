"""rsl-rl VecEnv adapter over BoxEnv: torch tensors in and out, curriculum bookkeeping."""

import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from privreal.curriculum import Curriculum
from privreal.tasks.env import START_PLACES, BoxEnv

DEMO_PLACE = START_PLACES.index("demo")


class PrivilegedVecEnv(VecEnv):
    """Feeds finished episodes to the curriculum; its changes reach envs at their reset."""

    def __init__(self, env: BoxEnv, curriculum: Curriculum):
        self.env = env
        self.curriculum = curriculum
        self.num_envs = env.num_envs
        self.num_actions = env.cfg.control.num_actions
        self.max_episode_length = env.max_steps
        self.device = "cpu"
        self.cfg = env.cfg.to_dict()
        self.episode_length_buf = torch.zeros(env.num_envs, dtype=torch.long)
        self.apply_curriculum()
        env.reset(np.arange(env.num_envs))  # the first episodes too run under the curriculum
        self._obs = self._tensordict(*env.observe())
        self._returns = np.zeros(self.num_envs)  # running return of each env's episode
        self.reset_stats()

    def apply_curriculum(self) -> None:
        s = self.curriculum.state
        self.env.set_privileges(s.stage, s.delta_r, s.alpha, s.version)
        if self.env.has_demos:
            self.env.set_demo_steps(s.demo_steps)

    def reset_stats(self) -> None:
        """Clear the per-iteration statistics (gate-open fraction, episode outcomes); episode
        returns keep accumulating across iterations."""
        self.stats = {
            "steps": 0,
            "gate_open": 0,
            "reflex": 0,  # episodes from ordinary starts that the reflex ended
            "returns": [],  # of finished episodes from ordinary starts
            # finished episodes and their successes by START_PLACES index (0: ordinary)
            "place_episodes": np.zeros(len(START_PLACES), dtype=int),
            "place_successes": np.zeros(len(START_PLACES), dtype=int),
            # demo starts from the front half of the curriculum's demo window: [episodes, successes]
            "demo_front": np.zeros(2, dtype=int),
            "terms": {},
        }

    @staticmethod
    def _tensordict(obs: np.ndarray, critic: np.ndarray) -> TensorDict:
        return TensorDict(
            {
                "policy": torch.tensor(obs, dtype=torch.float32),
                "critic": torch.tensor(critic, dtype=torch.float32),
            },
            batch_size=[obs.shape[0]],
        )

    def get_observations(self) -> TensorDict:
        return self._obs

    def step(self, actions: torch.Tensor):
        r = self.env.step(actions.detach().cpu().numpy())
        done = r.terminated | r.truncated
        self._returns += r.reward
        st = self.stats
        st["steps"] += self.num_envs
        st["gate_open"] += int(r.gate.sum())
        for name, value in r.terms.items():
            st["terms"][name] = st["terms"].get(name, 0.0) + float(value.sum())
        idx = np.flatnonzero(done)
        if len(idx):
            counted = idx[r.finished_place[idx] == 0]  # pre-grasp starts never count
            st["returns"].extend(self._returns[counted].tolist())
            st["reflex"] += int(r.reflex[counted].sum())
            np.add.at(st["place_episodes"], r.finished_place[idx], 1)
            np.add.at(st["place_successes"], r.finished_place[idx], r.episode_success[idx])
            self._returns[idx] = 0.0
            self.curriculum.record(
                r.episode_success[counted].tolist(), r.finished_versions[counted].tolist()
            )
            window = self.curriculum.state.demo_steps
            if window is not None:  # the window's front half decides its moves
                demo = idx[r.finished_place[idx] == DEMO_PLACE]
                lo, hi = window
                at = r.finished_demo_step[demo]
                front = demo[(at >= lo) & (at < lo + (hi - lo) // 2)]
                self.curriculum.record(
                    r.episode_success[front].tolist(),
                    r.finished_versions[front].tolist(),
                    demo=True,
                )
                st["demo_front"] += [len(front), int(r.episode_success[front].sum())]
        self.episode_length_buf = torch.from_numpy(self.env.step_count.copy())
        self._obs = self._tensordict(r.obs, r.critic_obs)
        extras = {"time_outs": torch.tensor(r.truncated, dtype=torch.float32), "log": {}}
        return (
            self._obs,
            torch.tensor(r.reward, dtype=torch.float32),
            torch.tensor(done, dtype=torch.float32),
            extras,
        )
