"""Retime and check ~10 s random smooth Panda paths; print one JSON object.

retime_s_per_10s_segment, validation_s_per_10s: wall time per 10 s of exported motion.
duration_ratio: exported duration / toppra's time-optimal duration under the same velocity and
acceleration limits (worst path). path_deviation_rad: worst path. toppra_s_per_10s and
retime_over_toppra_time: the baseline toppra-only time (same limits, same gridpoints) in this
run and the retimer's time relative to it. Run: python benchmarks/retime_check.py
"""

import json
import time

import numpy as np

from privreal.check import Table, check_segment
from privreal.retime import retime
from privreal.retime.samples import random_smooth_path
from privreal.retime.toppra_profile import path_through, time_optimal
from privreal.robot.limits import load_limits

SEEDS = range(10)
SAFETY = 0.5
N_WAYPOINTS, N_HARMONICS = 160, 8  # about 5-6 s of motion per path at safety 0.5
TABLE = Table(0.0, (0.2, 0.8, -0.25, 0.25))  # the simulation scene's table, as distill checks it


def measure() -> dict:
    """The figures above, as a dict."""
    limits = load_limits("panda")
    v = SAFETY * limits.dq_max_effective
    a = SAFETY * limits.ddq_max_effective
    t_retime = t_check = t_toppra = motion = 0.0
    ratios, deviations = [], []
    for seed in SEEDS:
        wp = random_smooth_path(seed, n_waypoints=N_WAYPOINTS, n_harmonics=N_HARMONICS)
        t0 = time.perf_counter()
        reference = time_optimal(
            path_through(wp), v, a, int(np.clip(10 * (len(wp) - 1), 500, 1000))
        )
        t1 = time.perf_counter()
        res = retime(wp, limits, safety=SAFETY)
        t2 = time.perf_counter()
        check_segment(res.segment, limits, table=TABLE)
        t3 = time.perf_counter()
        t_toppra, t_retime, t_check = t_toppra + t1 - t0, t_retime + t2 - t1, t_check + t3 - t2
        motion += res.segment.duration_s
        ratios.append(res.segment.duration_s / reference.duration)
        deviations.append(res.path_deviation_rad)
    per10 = 10.0 / motion
    return {
        "paths": len(SEEDS),
        "motion_s": round(motion, 3),
        "retime_s_per_10s_segment": round(t_retime * per10, 4),
        "validation_s_per_10s": round(t_check * per10, 4),
        "duration_ratio": round(max(ratios), 5),
        "duration_ratio_median": round(float(np.median(ratios)), 5),
        "path_deviation_rad": float(f"{max(deviations):.3g}"),
        "toppra_s_per_10s": round(t_toppra * per10, 4),
        "retime_over_toppra_time": round(t_retime / t_toppra, 2),
    }


if __name__ == "__main__":
    print(json.dumps(measure()))
