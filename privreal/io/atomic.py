"""Atomic output: write to a temporary file beside the target, then rename."""

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from privreal.errors import BadInput


def check_writable_dir(directory: Path) -> None:
    """Raise BadInput unless `directory` exists (or can be created) and is writable."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BadInput(f"cannot create output folder {directory}: {exc.strerror}") from None
    if not os.access(directory, os.W_OK):
        raise BadInput(f"output folder {directory} is not writable; choose another --out")


def check_writable_target(target: Path) -> None:
    """Raise BadInput unless `target` can be written as a file (its folder is writable and it
    is not itself a folder). Call it before long work whose result goes there."""
    target = Path(target)
    if target.is_dir():
        raise BadInput(f"{target} is a folder; give a file name for the output")
    check_writable_dir(target.parent)


@contextlib.contextmanager
def atomic_path(target: Path) -> Iterator[Path]:
    """Yield a temporary path in target's folder; rename it onto `target` on success.

    On any exception the temporary file is removed and `target` is left untouched.
    """
    target = Path(target)
    check_writable_target(target)
    # The temporary name keeps the suffix: writers that pick a format by extension work.
    fd, tmp = tempfile.mkstemp(
        prefix=f".{target.name}.", suffix=f".tmp{target.suffix}", dir=target.parent
    )
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; outputs get the usual permissions
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, target)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def write_bytes_atomic(target: Path, data: bytes) -> None:
    with atomic_path(target) as tmp:
        tmp.write_bytes(data)


def write_text_atomic(target: Path, text: str) -> None:
    write_bytes_atomic(target, text.encode())
