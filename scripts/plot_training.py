"""Learning curves from metrics.csv files, stage switches marked; writes one PNG.

Usage: python scripts/plot_training.py OUT.png LABEL=runs/x/metrics.csv [LABEL=...]
           (a run may be a lineage through branches: LABEL=a.csv@0-3649+b.csv@3650-4556)
           [--from-m 16.5]  (only env steps from 16.5 million on: a closer look at a stage)
           [--mark 39.0=hand box]  (a dashed black line at 39.0 million: a change to the run)
Panels against env steps: no-privilege eval success, training success (ordinary starts,
with the episode's privileges), success from pre-grasp starts (all; push starts alone, in
files that have the column), mean episode return,
curriculum progress (stage + alpha/alpha_start, Delta_R), gate-open fraction, episodes the
reflex ended (in files that have the column); dotted lines where the curriculum changed.
Noisy per-iteration series are smoothed over 20 iterations.
"""

import argparse
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from summarize_training import read_run  # noqa: E402  (scripts/ is on a script's path)


def read(spec: str) -> dict[str, list[float]]:
    rows = read_run(spec)
    return {k: [r.get(k, math.nan) for r in rows] for k in rows[0]} if rows else {}


def main(out: str, runs: list[str], from_m: float, marks: list[str]) -> None:
    panels = [
        ("eval_success_rate", "success, no privileges"),
        ("success_rate", "success (training)"),
        ("helped_success_rate", "success, pre-grasp starts"),
        ("push_start_success_rate", "success, push starts"),
        ("demo_start_success_rate", "success, demo starts"),
        ("demo_front_success_rate", "success, demo starts in the window's front half"),
        ("mean_reward", "mean episode return"),
        ("progress", "stage + alpha/0.85; Delta_R"),
        ("gate_open_fraction", "gate open"),
        ("reflex_fraction", "ended by the reflex"),
        ("learning_rate", "learning rate (log)"),
        ("kl", "KL per update (log)"),
    ]
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, 25), sharex=True)
    for run_index, spec in enumerate(runs):
        label, path = spec.split("=", 1)
        color = f"C{run_index}"  # one colour per run in every panel
        m = read(path)
        if m:
            keep = [i for i, s in enumerate(m["env_steps"]) if s >= from_m * 1e6]
            m = {k: [v[i] for i in keep] for k, v in m.items()}
        if not m or not m["env_steps"]:
            continue
        steps = [s / 1e6 for s in m["env_steps"]]
        switches = [
            steps[i]
            for i in range(1, len(steps))
            if (m["stage"][i], m["delta_r"][i], m["alpha"][i])
            != (m["stage"][i - 1], m["delta_r"][i - 1], m["alpha"][i - 1])
        ]
        m["progress"] = [s + a / 0.85 for s, a in zip(m["stage"], m["alpha"], strict=True)]
        for ax, (key, title) in zip(axes, panels, strict=True):
            if key not in m:  # older metrics files
                continue
            pts = [(x, y) for x, y in zip(steps, m[key], strict=True) if y == y]  # drop NaN
            ys = [p[1] for p in pts]
            if key in (
                "success_rate",
                "helped_success_rate",
                "push_start_success_rate",
                "demo_start_success_rate",
                "demo_front_success_rate",
                "mean_reward",
                "reflex_fraction",
            ):
                ys = [
                    sum(ys[max(0, i - 19) : i + 1]) / len(ys[max(0, i - 19) : i + 1])
                    for i in range(len(ys))
                ]
            ax.plot([p[0] for p in pts], ys, label=label, color=color)
            if key == "progress":
                ax.plot(steps, m["delta_r"], color=color, linestyle="--", linewidth=0.8)
            for x in switches:
                ax.axvline(x, color=color, linestyle=":", linewidth=0.8)
            ax.set_ylabel(title, fontsize=8)
            if key in ("learning_rate", "kl"):
                ax.set_yscale("log")
    for mark in marks:
        at, text = mark.split("=", 1)
        for ax in axes:
            ax.axvline(float(at), color="black", linestyle="--", linewidth=0.8)
        axes[0].annotate(text, (float(at), 1.0), xycoords=("data", "axes fraction"), fontsize=7)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("env steps (millions); dotted: curriculum changes")
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out")
    parser.add_argument("runs", nargs="+", metavar="LABEL=METRICS.csv")
    parser.add_argument("--from-m", type=float, default=0.0, help="first env step, millions")
    parser.add_argument(
        "--mark", action="append", default=[], metavar="M=TEXT", help="a change at M million"
    )
    args = parser.parse_args()
    main(args.out, args.runs, args.from_m, args.mark)
