"""Errors users read. The CLI maps them to exit codes: BadInput -> 2, CheckFailed -> 1."""


class PrivrealError(Exception):
    """Base class; the message is one line: what was wrong, what to do."""

    exit_code = 1


class BadInput(PrivrealError):
    """Unreadable or malformed input, bad option, unwritable output path (exit 2)."""

    exit_code = 2


class CheckFailed(PrivrealError):
    """The command ran but its result failed its checks (exit 1)."""

    exit_code = 1


class RetimeFailed(CheckFailed):
    """A path could not be retimed within the limits (toppra or ruckig found no solution)."""


class RobotStopped(PrivrealError):
    """The real robot or its gripper stopped a plan that had started (exit 1)."""

    exit_code = 1
