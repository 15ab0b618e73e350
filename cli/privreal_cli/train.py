"""`privreal train` and `privreal play`."""

from pathlib import Path

import typer

from privreal.tasks.config import CURRICULUM_MODES, TASKS
from privreal_cli.common import command, emit_json, log


def register(app: typer.Typer) -> None:
    app.command("train")(train_command)
    app.command("play")(play_command)


@command
def train_command(
    task: str = typer.Option("push-grasp", help=f"One of: {', '.join(TASKS)}."),
    curriculum: str = typer.Option("full", help=f"One of: {', '.join(CURRICULUM_MODES)}."),
    num_envs: int = typer.Option(256, help="Parallel simulations."),
    iterations: int = typer.Option(1000, help="PPO iterations (total, including resumed ones)."),
    seed: int = typer.Option(0),
    out: Path = typer.Option(Path("runs/push-grasp"), help="Output folder."),
    resume: Path | None = typer.Option(None, help="Checkpoint to continue from."),
    eval_interval: int = typer.Option(10, help="Iterations between no-privilege evaluations."),
    pregrasp_fraction: float = typer.Option(
        0.0, help="Fraction of resets starting with the open hand near a side grasp (not counted)."
    ),
    threads: int = typer.Option(
        2, help="Physics threads: 2 for one run on 2 cores, 1 each for two runs side by side."
    ),
    action_distribution: str | None = typer.Option(
        None,
        help="The policy's head: gaussian (default) or beta (bounded to the env's action clip). "
        "A resume keeps its checkpoint's.",
    ),
    json_out: bool = typer.Option(False, "--json", help="Print a JSON summary on stdout."),
) -> None:
    """Train a policy with rsl-rl PPO and the privileged-action curriculum."""
    from privreal.errors import BadInput
    from privreal.tasks.config import task_config
    from privreal.train.ppo import PPOConfig
    from privreal.train.trainer import TrainSettings, train

    if action_distribution is not None and resume is not None:
        raise BadInput(
            "--action-distribution applies to a new run; a resume keeps its checkpoint's head"
        )
    if action_distribution == "beta":  # bounded by construction: no bounds loss
        ppo = PPOConfig(action_distribution="beta", action_bound_loss=0.0)
    else:
        ppo = PPOConfig(action_distribution=action_distribution or "gaussian")

    task_config(task)  # validates the task name before anything is built
    from privreal.curriculum import Curriculum

    Curriculum(curriculum, task_config(task).privileges)  # validates the mode
    summary = train(
        TrainSettings(
            task=task,
            curriculum=curriculum,
            num_envs=num_envs,
            iterations=iterations,
            seed=seed,
            out=out,
            resume=resume,
            eval_interval=eval_interval,
            pregrasp_start_fraction=pregrasp_fraction,
            nthread=threads,
            ppo=ppo,
        )
    )
    if json_out:
        emit_json(summary)
    else:
        log(f"checkpoint: {summary['checkpoint']}  stage {summary['curriculum']['stage']}")


@command
def play_command(
    checkpoint_path: Path = typer.Argument(..., metavar="CKPT", help="checkpoint.pt"),
    episodes: int = typer.Option(16, help="Episodes to evaluate."),
    seed: int = typer.Option(0),
    video: Path | None = typer.Option(None, help="Write an MP4/GIF of environment 0."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object on stdout."),
) -> None:
    """Evaluate a checkpoint without privileges (stage-3 physics, default randomization)."""
    from privreal.errors import BadInput
    from privreal.train import checkpoint
    from privreal.train.evaluate import evaluate

    if episodes <= 0:
        raise BadInput(f"--episodes must be positive, got {episodes}")
    ckpt = checkpoint.load(checkpoint_path)
    cfg = checkpoint.task_config_of(ckpt)
    policy = checkpoint.policy_from_checkpoint(ckpt)
    if video is not None:
        from privreal.sim.render import record_video

        result = record_video(policy, cfg, episodes, seed, video)
    else:
        result = evaluate(policy, cfg, episodes, seed)
    result = {"checkpoint": str(checkpoint_path), "task": cfg.task, "seed": seed, **result}
    if json_out:
        emit_json(result)
    else:
        typer.echo(
            f"{cfg.task}: success rate {result['success_rate']:.3f} over "
            f"{episodes} episodes, mean return {result['mean_return']:.2f}, "
            f"reflex stops {result['reflex_rate']:.2f}"
        )
