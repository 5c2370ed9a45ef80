"""Figures of ``report.md``: per-step time per solver (pooled) and per exercise."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .targets import TARGET_CASCADE_US, TARGET_ICAT_US


def step_time_figure(result) -> Path | None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = {
        s: (
            np.concatenate([r.step_time for r in result.records if r.solver == s] or [[]]),
            np.concatenate([r.solve_time for r in result.records if r.solver == s] or [[]]),
        )
        for s in result.solvers
    }
    data = {s: v for s, v in data.items() if v[0].size}
    if not data:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharey=True)
    labels = list(data)
    for ax, k, title in ((axes[0], 0, "whole control step"), (axes[1], 1, "solve only")):
        values = [np.clip(data[s][k] * 1e6, 1e-1, None) for s in labels]
        ax.boxplot(values, whis=(5, 95), showfliers=False, tick_labels=labels)
        for i, v in enumerate(values, start=1):
            ax.plot(i, np.max(v), marker="v", color="0.4", ms=5)
        if k == 0:
            ax.axhline(TARGET_CASCADE_US, color="tab:green", ls="--", lw=1, label="300 µs target")
            ax.axhline(TARGET_ICAT_US, color="tab:red", ls="--", lw=1, label="1 ms target")
        ax.set_yscale("log")
        ax.set_title(f"{title} (all exercises pooled)", fontsize=10)
        ax.tick_params(axis="x", rotation=25, labelsize=8)
        ax.grid(True, axis="y", which="both", lw=0.4, alpha=0.6)
    axes[0].set_ylabel("time per step (µs)")
    axes[0].legend(fontsize=8, loc="upper right")
    fig.suptitle(
        "Per-step time per solver: box = quartiles, whiskers = 5th–95th percentile, ▼ = max",
        fontsize=10,
    )
    fig.tight_layout()
    path = result.out / "figures" / "step_time.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def step_time_by_exercise_figure(result) -> Path | None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [sc.name for sc in result.scenarios]
    if not names:
        return None
    fig, ax = plt.subplots(figsize=(max(6, 0.7 * len(names) + 3), 4.2))
    markers = "os^Dv<>P*X"
    for j, s in enumerate(result.solvers):
        ys = []
        for n in names:
            row = next((r.row for r in result.records if r.scenario == n and r.solver == s), None)
            ys.append(row.get("step_median_us", math.nan) if row and not row["error"] else math.nan)
        ax.plot(range(len(names)), ys, marker=markers[j % len(markers)], ls="", label=s)
    ax.set_xticks(range(len(names)), names, rotation=35, ha="right", fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("median step time (µs)")
    ax.grid(True, which="both", lw=0.4, alpha=0.6)
    ax.legend(fontsize=8, ncol=3)
    ax.set_title("Median time per control step, per exercise and solver", fontsize=10)
    fig.tight_layout()
    path = result.out / "figures" / "step_time_by_exercise.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
