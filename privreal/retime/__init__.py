"""Retiming: joint paths -> rest-to-rest 1 kHz streams within Franka's limits."""

from privreal.retime.retimer import RetimeResult, retime, retime_path
from privreal.retime.smoothing import smooth_and_reduce

__all__ = ["RetimeResult", "retime", "retime_path", "smooth_and_reduce"]
