"""Robot data: limits (robots/*.toml), the Pinocchio model of the Panda."""

from privreal.robot.limits import ROBOTS, RobotLimits, load_limits

__all__ = ["ROBOTS", "RobotLimits", "load_limits"]
