"""Figures: cumulative-reward curves with CI bands (`curves_<dataset>.png`), and saving
any figure atomically."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from ..files import atomic_write
from .stats import curve_band


def plot_curves(rows, dataset, policies, confidence=0.95, ax=None):
    """Cumulative reward vs step (mean and CI band per policy) on `ax`; returns the axes."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 4.2))
    for policy in policies:
        curves = [r["cumulative"] for r in rows
                  if r["dataset"] == dataset and r["policy"] == policy and r["split"] == "test"]
        if not curves:
            continue
        mean, lo, hi = curve_band(np.array(curves), confidence)
        steps = np.arange(len(mean))
        line, = ax.plot(steps, mean, label=f"{policy} (n={len(curves)})", lw=1.8)
        ax.fill_between(steps, lo, hi, color=line.get_color(), alpha=0.2, lw=0)
    ax.set_xlabel("step t")
    ax.set_ylabel("cumulative reward (coverage / F(V))")
    ax.set_title(f"{dataset}: mean and {confidence:.0%} CI over test worlds")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    return ax


def save_figure(fig, path: Path) -> None:
    """Save `fig` as a PNG at `path`, atomically (no timestamps in the metadata)."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=120, bbox_inches="tight", metadata={"Software": None})
    atomic_write(path, buffer.getvalue())
