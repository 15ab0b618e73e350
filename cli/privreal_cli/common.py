"""What every command shares: error reporting, JSON output, option parsing helpers."""

import functools
import json
import sys
from collections.abc import Callable

import typer

from privreal.errors import BadInput, PrivrealError


def command(fn: Callable) -> Callable:
    """Wrap a command: PrivrealError -> one line on stderr and its exit code, no traceback."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except PrivrealError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(exc.exit_code) from None
        except KeyboardInterrupt:
            typer.echo("interrupted", err=True)
            raise typer.Exit(130) from None

    return wrapper


def emit_json(obj: dict) -> None:
    """Print one JSON object on stdout (logs and progress go to stderr)."""
    sys.stdout.write(json.dumps(obj, default=_json_default) + "\n")
    sys.stdout.flush()


def _json_default(value):
    import numpy as np

    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


def log(message: str) -> None:
    typer.echo(message, err=True)


def parse_floats(text: str, count: int, option: str) -> list[float]:
    """Parse 'a,b,c' into `count` floats, or raise BadInput naming the option."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != count:
        raise BadInput(f"{option} takes {count} comma-separated numbers, got {text!r}")
    return values
