"""The `privreal` application: registers the commands of each area."""

import typer

from privreal_cli import calib, pipeline, train

app = typer.Typer(
    name="privreal",
    help="Train Franka skills with privileged actions in MuJoCo and distill them into "
    "trajectories a real Franka can execute.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
train.register(app)
pipeline.register(app)
calib.register(app)


def main() -> None:
    app()
