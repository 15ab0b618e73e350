"""The independent checker: does a 1 kHz stream stay within every limit of the real robot?"""

from privreal.check.checker import check_segment, check_trajectory
from privreal.check.model_based import Table, joint_torques

__all__ = ["Table", "check_segment", "check_trajectory", "joint_torques"]
