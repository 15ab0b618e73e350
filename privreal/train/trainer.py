"""The training loop: rsl-rl PPO with the privileged-action curriculum, resumable at any kill.

Per iteration: collect `num_steps_per_env` steps from every env, PPO update, curriculum
decision, one metrics.csv row, then the checkpoint (atomically). On resume, metrics rows at or
past the checkpoint's iteration are dropped, so a kill anywhere loses or duplicates no row.
"""

import contextlib
import csv
import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch
from rsl_rl.runners import OnPolicyRunner
from tqdm import tqdm

from privreal.curriculum import Curriculum
from privreal.errors import BadInput
from privreal.io.atomic import check_writable_dir, write_text_atomic
from privreal.privileges import force_active
from privreal.tasks.config import task_config
from privreal.tasks.env import START_PLACES, BoxEnv
from privreal.train import checkpoint
from privreal.train.evaluate import evaluate
from privreal.train.ppo import PPOConfig
from privreal.train.vecenv import PrivilegedVecEnv

METRICS_COLUMNS = (
    "iteration",
    "env_steps",
    "mean_reward",
    "success_rate",
    "stage",
    "delta_r",
    "alpha",
    "steps_per_s",
    "gate_open_fraction",
    "eval_success_rate",
    "episodes",
    "collect_s",
    "update_s",
    "curriculum_success_rate",
    "helped_success_rate",
    *(f"{place}_start_success_rate" for place in START_PLACES[1:]),
    "learning_rate",
    "kl",
    "reflex_fraction",
    "demo_front_success_rate",
)


@dataclasses.dataclass(frozen=True)
class TrainSettings:
    task: str = "push-grasp"
    curriculum: str = "full"
    num_envs: int = 256
    iterations: int = 1000
    seed: int = 0
    out: Path = Path("runs/push-grasp")
    resume: Path | None = None
    nthread: int = 2
    eval_interval: int = 10  # iterations between no-privilege evaluations
    eval_episodes: int = 32
    checkpoint_interval: int = 50  # iterations between kept model_<iter>.pt
    success_window: int | None = None  # defaults to the task config's (256)
    pregrasp_start_fraction: float | None = None  # defaults to the task config's (0)
    ppo: PPOConfig = PPOConfig()
    progress: bool = True


def _validate(s: TrainSettings) -> None:
    if s.pregrasp_start_fraction is not None and not 0.0 <= s.pregrasp_start_fraction <= 1.0:
        raise BadInput(f"--pregrasp-fraction must be in [0, 1], got {s.pregrasp_start_fraction}")
    for name in ("num_envs", "iterations", "eval_interval", "eval_episodes", "checkpoint_interval"):
        if getattr(s, name) <= 0:
            raise BadInput(f"--{name.replace('_', '-')} must be positive, got {getattr(s, name)}")
    if s.nthread <= 0:
        raise BadInput(f"--threads must be positive, got {s.nthread}")


def train(s: TrainSettings) -> dict:
    """Train; returns a summary (final iteration, curriculum state, paths)."""
    _validate(s)
    cfg = task_config(s.task)
    resumed = checkpoint.load(s.resume, task=s.task) if s.resume is not None else None
    if resumed is not None:
        cfg = checkpoint.task_config_of(resumed)
        ppo = checkpoint.ppo_config_of(resumed)
        infos = resumed["infos"]
        if infos["curriculum"]["mode"] != s.curriculum:
            raise BadInput(
                f"{s.resume} was trained with --curriculum "
                f"{infos['curriculum']['mode']}, not {s.curriculum}"
            )
    else:
        ppo = s.ppo
        overrides = {
            k: v
            for k, v in (
                ("success_window", s.success_window),
                ("pregrasp_start_fraction", s.pregrasp_start_fraction),
            )
            if v is not None
        }
        cfg = cfg.replace(privileges=dataclasses.replace(cfg.privileges, **overrides))
    out = Path(s.out)
    check_writable_dir(out)

    torch.set_num_threads(1)  # one torch thread: robust on 2 cores (see docs/benchmarks.md)
    torch.manual_seed(s.seed)
    curriculum = (
        Curriculum.from_state_dict(resumed["infos"]["curriculum"], cfg.privileges)
        if resumed
        else Curriculum(s.curriculum, cfg.privileges)
    )
    env = BoxEnv(cfg, s.num_envs, seed=s.seed, nthread=s.nthread, help_starts=True)
    venv = PrivilegedVecEnv(env, curriculum)
    with contextlib.redirect_stdout(sys.stderr):  # rsl-rl prints the models; keep stdout clean
        runner = OnPolicyRunner(venv, ppo.runner_cfg(), log_dir=None, device="cpu")
    start, env_steps = 0, 0
    # Spread episode starts over the horizon so resets do not all fall in one iteration.
    env.step_count[:] = env.rng.integers(0, env.max_steps, size=env.num_envs)
    if resumed:
        runner.alg.load(resumed, None, strict=True)
        if ppo.schedule == "fixed":  # the stored optimizer carries the adaptive rate
            runner.alg.learning_rate = ppo.learning_rate
            for group in runner.alg.optimizer.param_groups:
                group["lr"] = ppo.learning_rate
        start, env_steps = resumed["infos"]["iteration"], resumed["infos"]["env_steps"]
        torch.set_rng_state(torch.tensor(resumed["infos"]["rng"]["torch"], dtype=torch.uint8))
        env.rng.bit_generator.state = resumed["infos"]["rng"]["numpy"]
    write_text_atomic(
        out / "config.json",
        json.dumps(
            {
                "task_config": cfg.to_dict(),
                "ppo": dataclasses.asdict(ppo),
                "settings": {k: str(v) for k, v in dataclasses.asdict(s).items()},
            },
            indent=2,
        ),
    )
    metrics_path = out / "metrics.csv"
    _truncate_metrics(metrics_path, start)

    from torch.utils.tensorboard import SummaryWriter

    writer = SummaryWriter(log_dir=str(out / "tb"), purge_step=start)
    alg = runner.alg
    alg.train_mode()
    obs = venv.get_observations()
    eval_rate = float("nan")
    bar = tqdm(
        range(start, s.iterations),
        initial=start,
        total=s.iterations,
        file=sys.stderr,
        disable=not s.progress,
        desc=f"train {s.task} ({s.curriculum})",
        unit="it",
    )
    for it in bar:
        t0 = time.perf_counter()
        venv.reset_stats()
        with torch.inference_mode():
            for _ in range(ppo.num_steps_per_env):
                actions = alg.act(obs)
                obs, rewards, dones, extras = venv.step(actions)
                alg.process_env_step(obs, rewards, dones, extras)
            alg.compute_returns(obs)
        t1 = time.perf_counter()
        losses = alg.update()
        kl = _update_kl(alg)
        t2 = time.perf_counter()
        st = venv.stats
        env_steps += st["steps"]
        cur_rate = curriculum.success_rate
        force_was_on = force_active(curriculum.state.stage, cfg.privileges.force_in_stage1)
        changed = curriculum.update(it)
        if force_active(curriculum.state.stage, cfg.privileges.force_in_stage1) > force_was_on:
            checkpoint.zero_force_outputs(alg.actor.state_dict())  # the force starts at 0 N
        venv.apply_curriculum()
        if (it + 1) % s.eval_interval == 0 or it + 1 == s.iterations:
            alg.eval_mode()
            policy = checkpoint.policy_fn(alg.get_policy())
            eval_rate = evaluate(
                policy, cfg, s.eval_episodes, seed=s.seed + it + 1, nthread=s.nthread
            )["success_rate"]
            alg.train_mode()
        state = curriculum.state
        row = {
            "iteration": it,
            "env_steps": env_steps,
            "mean_reward": float(np.mean(st["returns"])) if st["returns"] else float("nan"),
            "stage": state.stage,
            "delta_r": state.delta_r,
            "alpha": state.alpha,
            "steps_per_s": st["steps"] / (t2 - t0),
            "gate_open_fraction": st["gate_open"] / st["steps"],
            "eval_success_rate": eval_rate,
            "collect_s": t1 - t0,
            "update_s": t2 - t1,
            "curriculum_success_rate": float("nan") if cur_rate is None else cur_rate,
            "learning_rate": alg.learning_rate,  # after this iteration's update
            "kl": kl,
        }
        episodes, successes = st["place_episodes"], st["place_successes"]
        row["success_rate"] = successes[0] / episodes[0] if episodes[0] else float("nan")
        row["episodes"] = int(episodes[0])  # ordinary starts
        row["reflex_fraction"] = st["reflex"] / episodes[0] if episodes[0] else float("nan")
        front_episodes, front_successes = st["demo_front"]
        row["demo_front_success_rate"] = (
            front_successes / front_episodes if front_episodes else float("nan")
        )
        helped = episodes[1:].sum()  # pre-grasp starts, all places
        row["helped_success_rate"] = successes[1:].sum() / helped if helped else float("nan")
        for i, place in enumerate(START_PLACES[1:], start=1):
            row[f"{place}_start_success_rate"] = (
                successes[i] / episodes[i] if episodes[i] else float("nan")
            )
        _append_metrics(metrics_path, row)
        for key, value in row.items():
            if key != "iteration":
                writer.add_scalar(f"train/{key}", value, it)
        for name, total in st["terms"].items():
            writer.add_scalar(f"reward/{name}", total / st["steps"], it)
        for name, value in losses.items():
            writer.add_scalar(f"loss/{name}", value, it)
        infos = checkpoint.infos_for(
            cfg,
            ppo,
            curriculum.state_dict(),
            s.seed,
            it + 1,
            env_steps,
            {"torch": torch.get_rng_state().tolist(), "numpy": env.rng.bit_generator.state},
        )
        saved = {**alg.save(), "iter": it + 1, "infos": infos}
        checkpoint.save(out / "checkpoint.pt", saved)
        if (it + 1) % s.checkpoint_interval == 0:
            checkpoint.save(out / f"model_{it + 1}.pt", saved)
        bar.set_postfix(
            stage=state.stage,
            dR=f"{state.delta_r:.2f}",
            alpha=f"{state.alpha:.3f}",
            succ=f"{row['success_rate']:.2f}",
            eval=f"{eval_rate:.2f}",
            changed="*" if changed else "",
            **({} if state.demo_steps is None else {"demo": "{}-{}".format(*state.demo_steps)}),
        )
    writer.close()
    return {
        "out": str(out),
        "checkpoint": str(out / "checkpoint.pt"),
        "iterations": s.iterations,
        "env_steps": env_steps,
        "curriculum": curriculum.state.to_dict(),
    }


def _update_kl(alg) -> float:
    """Mean KL(rollout policy || updated policy) over the rollout's samples, nats.

    What the adaptive schedule steers (it aims at 0.01 per mini-batch; it reads it cumulated
    over the epochs, so the rate it ends an update on is its lowest). The updated policy
    includes the normalizer's update. The rollout's storage is intact after `update`:
    clearing only rewinds its cursor."""
    storage = alg.storage
    with torch.inference_mode():
        alg.actor(storage.observations.flatten(0, 1), stochastic_output=True)
        new = alg.actor.output_distribution_params
        old = tuple(p.flatten(0, 1) for p in storage.distribution_params)
        return float(alg.actor.get_kl_divergence(old, new).mean())


def _truncate_metrics(path: Path, start: int) -> None:
    """Keep rows with iteration < start (the rows the checkpoint covers); rewrite atomically."""
    if not path.exists():
        if start > 0:
            return
        write_text_atomic(path, ",".join(METRICS_COLUMNS) + "\n")
        return
    with open(path, newline="") as f:
        # A row cut short by a kill mid-write has missing fields: drop it too.
        rows = [
            r
            for r in csv.DictReader(f)
            if None not in r.values() and "" not in r.values() and int(r["iteration"]) < start
        ]
    # A file from before a column existed: its rows get nan there.
    lines = [",".join(METRICS_COLUMNS)] + [
        ",".join(r.get(c, "nan") for c in METRICS_COLUMNS) for r in rows
    ]
    write_text_atomic(path, "\n".join(lines) + "\n")


def _append_metrics(path: Path, row: dict) -> None:
    if not path.exists():
        write_text_atomic(path, ",".join(METRICS_COLUMNS) + "\n")
    with open(path, "a") as f:
        f.write(",".join(_fmt(row[c]) for c in METRICS_COLUMNS) + "\n")
        f.flush()


def _fmt(value) -> str:
    return str(value) if isinstance(value, int | np.integer) else f"{float(value):.6g}"
