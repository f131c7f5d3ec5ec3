"""The friction-limiter experiment from Python, plotted with matplotlib: the paper circle on
grounds from mu = 0.05 to 1.0 under each torque limiter (scenes/sweeps/friction_limiter.toml,
100 runs; the plot of docs/experiments.md). Cell by cell in a notebook, or:

    python python/examples/friction_limiter.py [OUT.png] [--batch K]

The sweep resumes: a second call reads the runs back instead of running them again.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import twmr

ROOT = Path(__file__).resolve().parents[2]


def run_sweep(out="out", batch=1):
    """The sweep's table (one row per run) as numpy columns."""
    result = twmr.sweep(ROOT / "scenes" / "sweeps" / "friction_limiter.toml", out=out, batch=batch)
    print(f"{result.done} of {result.runs} runs done in {result.dir}")
    return result.table


def plot(table, path):
    """Tracking error after the transient against mu, one line per limiter (log scale)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 4.2), dpi=120)
    for mode in dict.fromkeys(table["limiter.mode"]):  # in the file's order
        rows = table["limiter.mode"] == mode
        done = rows & (table["status"] == "completed")
        order = np.argsort(table["ground.mu"][done])
        ax.plot(
            table["ground.mu"][done][order],
            table["rmse_after_transient"][done][order],
            marker="o",
            markersize=3,
            label=mode,
        )
    ax.set_yscale("log")
    ax.set_xlabel("ground friction coefficient mu")
    ax.set_ylabel("RMSE after the transient (m)")
    ax.set_title("Tracking error after the transient (t > 20 s), by torque limiter")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(title="limiter.mode")
    fig.tight_layout()
    fig.savefig(path)
    print(f"wrote {path}")


if __name__ == "__main__":
    args = sys.argv[1:]
    batch = 1
    if "--batch" in args:
        i = args.index("--batch")
        batch = int(args[i + 1])
        del args[i : i + 2]
    plot(run_sweep(batch=batch), args[0] if args else "out/friction_limiter_python.png")
