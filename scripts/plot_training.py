"""Learning curves from metrics.csv files, stage switches marked; writes one PNG.

Usage: python scripts/plot_training.py OUT.png LABEL=runs/x/metrics.csv [LABEL=...]
Panels against env steps: no-privilege eval success, training success (with privileges),
mean episode return, gate-open fraction; dotted lines where the curriculum changed.
"""

import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path: str) -> dict[str, list[float]]:
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]} if rows else {}


def main(out: str, runs: list[str]) -> None:
    panels = [
        ("eval_success_rate", "success, no privileges"),
        ("success_rate", "success (training, with privileges)"),
        ("mean_reward", "mean episode return"),
        ("gate_open_fraction", "gate open"),
    ]
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, 10), sharex=True)
    for spec in runs:
        label, path = spec.split("=", 1)
        m = read(path)
        if not m:
            continue
        steps = [s / 1e6 for s in m["env_steps"]]
        switches = [
            steps[i]
            for i in range(1, len(steps))
            if (m["stage"][i], m["delta_r"][i], m["alpha"][i])
            != (m["stage"][i - 1], m["delta_r"][i - 1], m["alpha"][i - 1])
        ]
        for ax, (key, title) in zip(axes, panels, strict=True):
            pts = [(x, y) for x, y in zip(steps, m[key], strict=True) if y == y]  # drop NaN
            (line,) = ax.plot([p[0] for p in pts], [p[1] for p in pts], label=label)
            for x in switches:
                ax.axvline(x, color=line.get_color(), linestyle=":", linewidth=0.8)
            ax.set_ylabel(title, fontsize=8)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("env steps (millions); dotted: curriculum changes")
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
