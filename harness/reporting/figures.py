"""Figures: cumulative-reward curves with CI bands (`curves_<dataset>.png`), and saving
any figure atomically."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from ..files import atomic_write
from .scores import score_matrix
from .stats import curve_band


def final_scores(rows, dataset: str, policy: str) -> dict:
    """{world index: final cumulative reward} of `policy` on the test worlds of `dataset`
    (`rows`: the store's rows or their `ScoreMatrix`)."""
    return score_matrix(rows).values(dataset, policy, "final")


def _legend_outside(ax):
    if ax.get_legend_handles_labels()[0]:  # a dataset none of whose episodes are stored draws no line
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False, borderaxespad=0.0)


def plot_curves(rows, dataset, policies, styles: dict, confidence=0.95, ax=None):
    """Cumulative reward (or the report's measure, where it has per-step values) vs step,
    mean and CI band per policy, on `ax`, one style per policy (`styles`: label -> Style);
    returns the axes."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(7.6, 4.2))
    from ..spec.measures import MEASURES

    scores = score_matrix(rows)
    bounds = MEASURES[scores.measure].bounds
    for policy in policies:
        curves = scores.curve_list(dataset, policy)
        if not curves:
            continue
        mean, lo, hi = curve_band(np.array(curves), confidence)
        lo, hi = np.clip(lo, *bounds), np.clip(hi, *bounds)  # a band past what the measure can be says nothing
        steps = np.arange(len(mean))
        style = styles[policy]
        label = f"{policy} (n={len(curves)})" + style.tag
        ax.plot(steps, mean, label=label, markevery=max(1, len(steps) // 10), **style.line())
        ax.fill_between(steps, lo, hi, color=style.color, alpha=0.12 if style.competes else 0.06, lw=0)
    ax.set_xlabel("step t")
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    _measure_axis(ax, scores.measure)
    ax.set_title(f"{dataset}: mean and {confidence:.0%} CI over test worlds")
    ax.grid(alpha=0.3)
    _legend_outside(ax)
    return ax


def _measure_axis(ax, measure: str) -> None:
    """The y axis of a per-step figure of `measure`: its name, and [0, 1] for a share."""
    from ..spec.measures import MEASURES

    if measure in ("final", "auc"):
        ax.set_ylabel("cumulative reward (coverage / F(V))")
    else:
        ax.set_ylabel(MEASURES[measure].description.split(" (")[0] if measure != "chamfer" else
                      "negated Chamfer distance (m)")
    if MEASURES[measure].share:
        ax.set_ylim(0, 1.02)


def plot_travel(rows, dataset, policies, styles: dict, budget: float, ax=None):
    """Cumulative reward against metres travelled (a budgeted dataset's view): per policy,
    the mean over its episodes of each one's reward after the last step within x metres;
    returns the axes."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(7.6, 4.2))
    scores = score_matrix(rows)
    metres = np.linspace(0.0, budget, 201)
    for policy in policies:
        curves, travels = scores.curves.get((dataset, policy), {}), scores.travels.get((dataset, policy), {})
        episodes = [(travels[key], curves[key]) for key in sorted(curves) if key in travels]
        if not episodes:
            continue
        reached = [curve[np.searchsorted(travel, metres, side="right") - 1] for travel, curve in episodes]
        style = styles[policy]
        ax.plot(metres, np.mean(reached, axis=0), label=f"{policy} (n={len(episodes)})" + style.tag,
                markevery=20, **style.line())
    ax.set_xlabel("metres travelled")
    _measure_axis(ax, scores.measure)
    ax.set_title(f"{dataset}: mean over test worlds, against travel (budget {budget:g} m)")
    ax.set_xlim(0, budget)
    ax.grid(alpha=0.3)
    _legend_outside(ax)
    return ax


def reference_policy(rows, dataset: str, policies, styles: dict) -> str | None:
    """The default reference of the difference plot: the heuristic of best mean final
    reward (else the best competing policy)."""
    from .compare import best_by_mean

    scores = {p: final_scores(rows, dataset, p) for p in policies}
    of_kinds = lambda kinds: [p for p in policies if styles[p].kind in kinds]  # noqa: E731
    return best_by_mean(scores, of_kinds({"heuristic"})) or best_by_mean(scores, of_kinds({"floor", "learner"}))


def plot_differences(rows, dataset, policies, styles: dict, reference: str, confidence=0.95, ax=None):
    """Forest plot: each policy's paired difference of final reward to `reference` (mean and
    CI over the test worlds both ran, paired by world id), with a zero line."""
    import matplotlib.pyplot as plt

    from .stats import paired_difference

    others = [p for p in policies if p != reference and final_scores(rows, dataset, p)]
    if ax is None:
        _, ax = plt.subplots(figsize=(7.6, 0.45 * len(others) + 1.4))
    base = final_scores(rows, dataset, reference)
    for y, policy in enumerate(reversed(others)):
        d = paired_difference(final_scores(rows, dataset, policy), base, confidence)
        style = styles[policy]
        ax.errorbar(d["mean"], y, xerr=[[d["mean"] - d["ci_lo"]], [d["ci_hi"] - d["mean"]]], color=style.color,
                    marker=style.marker, linestyle="none", capsize=3, ms=6)
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set_yticks(range(len(others)), [p + styles[p].tag for p in reversed(others)],
                  fontsize=8)
    ax.set_xlabel(f"final reward minus {reference}'s (paired by test world, {confidence:.0%} CI)")
    ax.set_title(f"{dataset}: difference to {reference}")
    ax.grid(axis="x", alpha=0.3)
    return ax


def plot_scores(rows, dataset, policies, styles: dict, ax=None):
    """Final reward per test world of each policy: a box per policy and the worlds as points."""
    import matplotlib.pyplot as plt

    present = [p for p in policies if final_scores(rows, dataset, p)]
    if ax is None:
        _, ax = plt.subplots(figsize=(max(5.0, 0.7 * len(present) + 1.5), 4.0))
    data = [list(final_scores(rows, dataset, p).values()) for p in present]
    if not data:
        ax.set_title(f"{dataset}: no episodes stored yet")
        return ax
    boxes = ax.boxplot(data, positions=range(len(present)), widths=0.6, showfliers=False, patch_artist=True,
                       medianprops={"color": "black"})
    jitter = np.random.default_rng(0)  # fixed: the same picture on every rewrite
    for x, (policy, values, box) in enumerate(zip(present, data, boxes["boxes"])):
        style = styles[policy]
        box.set_facecolor(style.color)
        box.set_alpha(0.25)
        ax.scatter(x + jitter.uniform(-0.18, 0.18, len(values)), values, s=12, color=style.color,
                   marker=style.marker, zorder=3)
    ax.set_xticks(range(len(present)), present, rotation=35, ha="right", fontsize=8)
    ax.set_ylabel("final cumulative reward")
    ax.set_ylim(0, 1.02)
    ax.set_title(f"{dataset}: final reward over the test worlds")
    ax.grid(axis="y", alpha=0.3)
    return ax


def figure_png(fig, tight: bool = True) -> bytes:
    """`fig` as PNG bytes (no timestamps in the metadata: the same figure, the same bytes),
    cropped to what it draws (`tight`: which draws the figure twice, once to measure it), or
    at its own size for a figure laid out with fixed margins."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=120, bbox_inches="tight" if tight else None, metadata={"Software": None})
    return buffer.getvalue()


def save_figure(fig, path: Path) -> None:
    """Save `fig` as a PNG at `path`, atomically."""
    atomic_write(path, figure_png(fig))
