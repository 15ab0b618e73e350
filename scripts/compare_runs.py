"""Runs side by side at equal env-step budgets, as one Markdown table (the comparison).

Usage: python scripts/compare_runs.py LABEL=runs/x/metrics.csv [LABEL=...] [--every 3.0]
           (a run may be a lineage through branches: LABEL=a.csv@0-3649+b.csv@3650-4556)
           [--from-m 0.0]  (windows from 0.0 million env steps on: branches from one point)

Rows are windows of `--every` million env steps from `--from-m`, up to the longest run. Per run and
window: the mean training success from ordinary starts (with the episode's privileges; in
stage 3 and for `--curriculum none` there are none), the mean no-privilege eval success (its
rows only), the mean episode return, and the curriculum's state at the window's last row
(stage, with Delta_R in m in stage 1 and alpha in stage 2). "-" where a run has no row in the
window, or no eval row.
"""

import argparse
import math

from summarize_training import read_run  # scripts/ is on the path of a script run from it


def mean(values: list[float]) -> float:
    values = [v for v in values if not math.isnan(v)]
    return sum(values) / len(values) if values else math.nan


def fmt(value: float, digits: int) -> str:
    return "-" if math.isnan(value) else f"{value:.{digits}f}"


def curriculum_state(row: dict[str, float]) -> str:
    stage = int(row["stage"])
    if stage == 1:
        return f"1 (dR {row['delta_r']:.2f})"
    if stage == 2:
        return f"2 (a {row['alpha']:.3f})"
    return "3"


def cells(rows: list[dict[str, float]]) -> list[str]:
    if not rows:
        return ["-"] * 4
    return [
        fmt(mean([r["success_rate"] for r in rows]), 3),
        fmt(mean([r["eval_success_rate"] for r in rows]), 3),
        fmt(mean([r["mean_reward"] for r in rows]), 1),
        curriculum_state(rows[-1]),
    ]


def table(runs: dict[str, list[dict[str, float]]], every_m: float, from_m: float) -> str:
    last_m = max(r[-1]["env_steps"] for r in runs.values() if r) / 1e6
    header = ["env steps (M)"]
    for label in runs:
        header += [f"{label}: ordinary", f"{label}: eval", f"{label}: return", f"{label}: stage"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for k in range(math.ceil((last_m - from_m) / every_m)):
        lo, hi = from_m + k * every_m, from_m + (k + 1) * every_m
        row = [f"{lo:.1f}-{hi:.1f}"]
        for rows in runs.values():
            row += cells([r for r in rows if lo <= r["env_steps"] / 1e6 < hi])
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", metavar="LABEL=CSV")
    parser.add_argument("--every", type=float, default=3.0, metavar="M")
    parser.add_argument("--from-m", type=float, default=0.0, metavar="M")
    args = parser.parse_args()
    runs = {}
    for spec in args.runs:
        label, path = spec.split("=", 1)
        runs[label] = read_run(path)
    print(table(runs, args.every, args.from_m))


if __name__ == "__main__":
    main()
