"""The `privreal` application: registers the commands of each area."""

import sys

import typer
from typer._click.exceptions import ClickException

from privreal_cli import calib, demo, pipeline, robot, train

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
robot.register(app)
demo.register(app)


def main() -> None:
    """Entry point: usage errors become one line on stderr and exit 2, like every bad input."""
    try:
        code = app(standalone_mode=False)
    except typer.Abort:
        typer.echo("interrupted", err=True)
        sys.exit(130)
    except ClickException as exc:
        if not exc.format_message():  # no arguments: the help was printed
            sys.exit(exc.exit_code)
        words, ctx = [], getattr(exc, "ctx", None)  # a usage error knows its (sub)command
        while ctx is not None and ctx.parent is not None:
            words.insert(0, ctx.info_name)
            ctx = ctx.parent
        hint = f"; see `{' '.join(['privreal', *words])} --help`"
        typer.echo(f"error: {exc.format_message().rstrip('.')}{hint}", err=True)
        sys.exit(exc.exit_code)
    sys.exit(code if isinstance(code, int) else 0)
