"""Robot data: limits (robots/*.toml), the Pinocchio model of the Panda; and the runner
(privreal.robot.runner: pylibfranka is needed only to drive a robot)."""

from privreal.robot.limits import ROBOTS, RobotLimits, load_limits

__all__ = ["ROBOTS", "RobotLimits", "load_limits"]
