"""Branch a training checkpoint: a copy whose curriculum stage, scene or PPO settings change.

    python scripts/branch_checkpoint.py SRC DST [--stage-3 | --alpha A | --task TASK]
        [--demo-steps LO HI]
        [--neutral-force] [--action-std FIRST:END=STD ...] [--privilege NAME=JSON ...]
        [--scene NAME=JSON ...] [--ppo NAME=JSON ...]

`privreal train --resume DST` then goes on from SRC's weights, normalizers, optimizer and
iteration under the changed settings (a resume takes them from the checkpoint, not from the
command line). `--stage-3` ends stage 2 where it is: alpha to its floor, the curriculum's
version up by one (episodes begun before do not count) and a history entry with no success
rate, since no promotion made it. `--alpha A` moves stage 2 to alpha A the same way, e.g.
to keep the force's strength where a change to its law would move it. `--task TASK`
carries SRC's weights, normalizers and optimizer over to another task (e.g. pivot-grasp from
a push-grasp policy): the task's name and its scene's table and walls, the curriculum back to
its first state (`Curriculum` of the same mode), windows cleared and a history entry, as a
promotion would; every other setting (privileges, reward, PPO) stays SRC's.
`--demo-steps` draws the demo starts from those control steps of the scripted rollouts only
(`PrivilegeConfig.pregrasp_demo_steps`, and the curriculum state's window, its outcomes
cleared). `--privilege` sets any other `PrivilegeConfig` field to a JSON value, e.g.
`pregrasp_demo_advance_steps=25`, `--scene` any `SceneConfig` field, e.g.
`table_half_xy=[0.3,0.2]` (the demo starts are the scripted rollouts in the branch's scene),
and `--ppo` any `PPOConfig` field, e.g. `gamma=0.995` (the
discount per 40 ms control step), `action_bound_loss=0.1` or `min_action_std=0.2` (a floor
under every action's std; `min_action_std=[0,0,0.3,0,0,0,0,0,0]` the z move's alone).
`--neutral-force` zeroes the actor's outputs for the virtual force
(`checkpoint.zero_force_outputs`, as the trainer does when a promotion switches the force
on), e.g. for a branch that switches it on with `force_in_stage1=true`.
`--action-std 0:3=0.3` sets a Gaussian head's exploration std of actions 0-2 (the TCP's
moves, in units of the action: x 2 cm) to 0.3, e.g. to explore again after PPO has
narrowed it.
Prints the changed fields as JSON.
"""

import argparse
import json
from pathlib import Path

from privreal.curriculum import Curriculum
from privreal.sim.scene import SceneConfig
from privreal.tasks.config import TASKS, PrivilegeConfig, task_config
from privreal.train import checkpoint
from privreal.train.ppo import PPOConfig


def branch(
    src: Path,
    dst: Path,
    stage_3: bool = False,
    alpha: float | None = None,
    demo_steps: list[int] | None = None,
    privileges: dict | None = None,
    ppo: dict | None = None,
    scene: dict | None = None,
    neutral_force: bool = False,
    action_std: dict[tuple[int, int], float] | None = None,
    task: str | None = None,
) -> dict:
    ckpt = checkpoint.load(src)
    infos = ckpt["infos"]
    changed = {}
    if task is not None:
        target = task_config(task).scene
        infos["task"] = infos["task_config"]["task"] = task
        for name in ("table_half_xy", "walls"):
            value = getattr(target, name)
            infos["task_config"]["scene"][name] = list(value) if isinstance(value, tuple) else value
        first = Curriculum(
            infos["curriculum"]["mode"], checkpoint.task_config_of(ckpt).privileges
        ).state
        changed["task"] = task
        changed["curriculum"] = _move_curriculum(
            infos, first.stage, first.delta_r, first.alpha, task=task
        )
    if neutral_force:
        changed["neutral_force"] = checkpoint.zero_force_outputs(ckpt["actor_state_dict"])
    std_param = ckpt["actor_state_dict"].get("distribution.std_param")
    if action_std and (
        std_param is None or checkpoint.ppo_config_of(ckpt).action_distribution != "gaussian"
    ):
        raise SystemExit(f"{src}: --action-std needs a Gaussian head with a std parameter")
    for (first, end), std in (action_std or {}).items():
        if not 0 <= first < end <= len(std_param) or std <= 0:
            raise SystemExit(f"--action-std {first}:{end}={std}: not actions of 0:{len(std_param)}")
        std_param[first:end] = std
        changed[f"action_std_{first}:{end}"] = std
    if stage_3 or alpha is not None:
        state = infos["curriculum"]["state"]
        if state["stage"] != 2:
            raise SystemExit(f"{src} is in stage {state['stage']}; --stage-3, --alpha: stage 2")
        pc = infos["task_config"]["privileges"]
        if alpha is not None and not pc["alpha_min"] <= alpha <= pc["alpha_start"]:
            raise SystemExit(f"--alpha {alpha}: outside [{pc['alpha_min']}, {pc['alpha_start']}]")
        stage, alpha = (3, pc["alpha_min"]) if stage_3 else (2, alpha)
        changed["curriculum"] = _move_curriculum(infos, stage, 0.0, alpha)
    for name, value in (ppo or {}).items():
        if name not in PPOConfig.__dataclass_fields__:
            raise SystemExit(f"--ppo {name}: not a PPOConfig field")
        infos["ppo"][name] = value
        changed[name] = value
    for name, value in (scene or {}).items():
        if name not in SceneConfig.__dataclass_fields__:
            raise SystemExit(f"--scene {name}: not a SceneConfig field")
        infos["task_config"]["scene"][name] = value
        changed[name] = value
    current = infos["task_config"]["privileges"]
    if demo_steps is not None:
        current["pregrasp_demo_steps"] = list(demo_steps)
        infos["curriculum"]["state"]["demo_steps"] = list(demo_steps)
        infos["curriculum"]["demo_window"] = []  # outcomes from the old window do not count
        changed["pregrasp_demo_steps"] = list(demo_steps)
    for name, value in (privileges or {}).items():
        if name not in PrivilegeConfig.__dataclass_fields__ or name == "pregrasp_demo_steps":
            raise SystemExit(
                f"--privilege {name}: not a PrivilegeConfig field (the demo window: --demo-steps)"
            )
        current[name] = value
        changed[name] = value
    cfg = checkpoint.task_config_of(ckpt)  # the configurations and the state still load
    checkpoint.ppo_config_of(ckpt)
    Curriculum.from_state_dict(infos["curriculum"], cfg.privileges)
    checkpoint.save(dst, ckpt)
    return changed


def _move_curriculum(infos: dict, stage: int, delta_r: float, alpha: float, **note) -> dict:
    """Move the checkpoint's curriculum to (stage, delta_r, alpha) as a promotion would: its
    version up by one, a history entry with no success rate (and `note`), the windows
    cleared. Returns the new state without its history."""
    state = infos["curriculum"]["state"]
    state.update(stage=stage, delta_r=delta_r, alpha=alpha, version=state["version"] + 1)
    state["history"].append(
        {
            "iteration": infos["iteration"],
            "stage": stage,
            "delta_r": delta_r,
            "alpha": alpha,
            "demo_steps": state["demo_steps"],
            "success_rate": None,
            **note,
        }
    )
    infos["curriculum"]["window"] = []
    infos["curriculum"]["demo_window"] = []
    return {k: v for k, v in state.items() if k != "history"}


def _name_value(text: str) -> tuple[str, object]:
    name, sep, value = text.partition("=")
    if not sep:
        raise argparse.ArgumentTypeError(f"{text!r} is not NAME=JSON")
    try:
        return name, json.loads(value)
    except json.JSONDecodeError as e:
        raise argparse.ArgumentTypeError(f"{text!r}: the value is not JSON ({e})") from e


def _action_std(text: str) -> tuple[tuple[int, int], float]:
    span, sep, std = text.partition("=")
    first, colon, end = span.partition(":")
    try:
        if not (sep and colon):
            raise ValueError
        return (int(first), int(end)), float(std)
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"{text!r} is not FIRST:END=STD, e.g. 0:3=0.3") from e


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("src", type=Path)
    parser.add_argument("dst", type=Path)
    moves = parser.add_mutually_exclusive_group()
    moves.add_argument("--stage-3", action="store_true", help="end stage 2: alpha to its floor")
    moves.add_argument("--alpha", type=float, default=None, help="stage 2 at this alpha")
    moves.add_argument("--task", choices=TASKS, default=None, help="another task, from stage 1")
    parser.add_argument("--demo-steps", type=int, nargs=2, default=None, metavar=("LO", "HI"))
    parser.add_argument("--privilege", type=_name_value, action="append", default=[])
    parser.add_argument("--scene", type=_name_value, action="append", default=[])
    parser.add_argument("--ppo", type=_name_value, action="append", default=[])
    parser.add_argument(
        "--neutral-force", action="store_true", help="the force's mean outputs to 0"
    )
    parser.add_argument("--action-std", type=_action_std, action="append", default=[])
    args = parser.parse_args()
    changed = branch(
        args.src,
        args.dst,
        args.stage_3,
        args.alpha,
        args.demo_steps,
        dict(args.privilege),
        dict(args.ppo),
        dict(args.scene),
        args.neutral_force,
        dict(args.action_std),
        args.task,
    )
    print(json.dumps(changed))


if __name__ == "__main__":
    main()
