"""`privreal demo`: the main job on the shipped policy, from playing it to a Franka export."""

from pathlib import Path
from typing import Annotated

import typer

from privreal.paths import POLICIES_DIR
from privreal_cli.common import command, emit_json, log

SHIPPED_POLICY = POLICIES_DIR / "push_grasp.pt"


def register(app: typer.Typer) -> None:
    app.command("demo")(demo)


@command
def demo(
    policy: Annotated[
        Path,
        typer.Option(
            help="Checkpoint to demonstrate (default: the shipped push-grasp; the shipped "
            "pivot-grasp is policies/pivot_grasp.pt)."
        ),
    ] = SHIPPED_POLICY,
    play_episodes: Annotated[int, typer.Option(help="Episodes played without privileges.")] = 16,
    distill_episodes: Annotated[int, typer.Option(help="Rollouts distilled.")] = 32,
    out: Annotated[Path, typer.Option(help="Output folder.")] = Path("runs/demo"),
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """The main job on the bundled defaults, in a few minutes on 2 cores.

    Plays the policy without privileges (seed 123), distills its rollouts into a trajectory
    library (OUT/<task>.mcap, e.g. push_grasp.mcap: filtered, retimed, checked, replayed),
    validates the library from the file alone and exports its most robust trajectory for a
    Franka (OUT/replay/).
    """
    from privreal.distill.pipeline import DistillConfig, distill
    from privreal.errors import BadInput
    from privreal.io.atomic import check_writable_dir
    from privreal.io.franka_csv import export_franka_csv
    from privreal.io.library import read_library
    from privreal.report import validate_library
    from privreal.robot.limits import load_limits
    from privreal.train import checkpoint
    from privreal.train.evaluate import evaluate

    for name, value in (
        ("--play-episodes", play_episodes),
        ("--distill-episodes", distill_episodes),
    ):
        if value <= 0:
            raise BadInput(f"{name} must be positive, got {value}")
    ckpt = checkpoint.load(policy)
    cfg = checkpoint.task_config_of(ckpt)
    actor = checkpoint.policy_from_checkpoint(ckpt)
    provenance = checkpoint.provenance(policy, ckpt)
    out.mkdir(parents=True, exist_ok=True)
    check_writable_dir(out)

    log(f"play: {play_episodes} episodes of {policy} without privileges")
    played = evaluate(actor, cfg, play_episodes, seed=123)
    library_path = out / f"{cfg.task.replace('-', '_')}.mcap"
    log(f"distill: {distill_episodes} rollouts into {library_path}")
    distilled = distill(
        actor, cfg, DistillConfig(episodes=distill_episodes), library_path, provenance=provenance
    )
    library = read_library(library_path)
    limits = load_limits(library.provenance.get("robot", "panda"))
    report = validate_library(library, limits)
    best = library.most_robust()
    files = export_franka_csv(best, limits, out / "replay", library.provenance)
    result = {
        **provenance,
        "task": cfg.task,
        "play": played,
        "distill": distilled,
        "validate": {"ok": report["ok"], "trajectories": len(report["trajectories"])},
        "export": {
            "trajectory": best.id,
            "replay_success_rate": best.replay_success_rate,
            "files": [str(f) for f in files],
        },
    }
    if json_out:
        emit_json(result)
        return
    typer.echo(
        f"play ({cfg.task}, no privileges): success {played['success_rate']:.2f} over "
        f"{play_episodes} episodes, reflex stops {played['reflex_rate']:.2f}\n"
        f"distill: {distilled['successes']}/{distilled['rollouts']} rollouts succeeded, "
        f"{distilled['trajectories']} trajectories in {library_path}\n"
        f"validate: {'all pass' if report['ok'] else 'FAIL'}\n"
        f"export: {best.id} (open-loop replay success {best.replay_success_rate:.2f}) to "
        f"{out / 'replay'} ({len(files)} files)"
    )
