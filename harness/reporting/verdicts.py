"""The aggregate section of a report (`aggregate.md`, `.csv`, `.tex`, `aggregate_profiles.png`):
verdicts across a suite's datasets, or across several suites' (`harness aggregate`), from
the stored episodes. The statistics are `harness.reporting.aggregate`'s; this module builds
their score matrices (policies x test worlds, paired by world id) and writes the results.

Policies are found by the roles their classes declare, whatever the suite names them: the
floor (`Policy.floor`: `random`) is a normalised score's 0, and the clairvoyant oracle that
normalises the dataset's problem kind (`Policy.normalises`: `oracle_gcb` the budgeted kinds,
`oracle_greedy` the others; another oracle where that one did not run) its 1. A dataset
without both is left out of the aggregates and named. Clairvoyant oracles are not
aggregated (the normalising one scores 1 by definition)."""

from __future__ import annotations

import warnings

import numpy as np

from . import aggregate as agg
from .scores import score_matrix
from .styles import ceiling, declared, is_floor
from .stats import describe

TAUS = np.linspace(0.0, 1.0, 51)


def matrices(rows: list[dict], strata: list[tuple[str, str, str]], measure: str = "final") -> dict:
    """{stratum: (policies, world ids, {policy: (n_replicates, n_worlds) raw scores}, the
    oracle, random, the oracles)} for each (stratum name, dataset name, problem kind), read
    from one `ScoreMatrix` keyed by stratum; a policy that did not run a world is NaN there."""
    names = {dataset: [] for _, dataset, _ in strata}
    for name, dataset, _ in strata:
        names[dataset].append(name)
    ids, mine = {}, []
    for r in rows:
        for name in names.get(r["dataset"], ()):
            if r.get("stratum", name) == name:
                mine.append(dict(r, dataset=name))
                ids.setdefault(name, {})[r["policy"]] = r.get("policy_spec", {}).get("id", r["policy"])
    table = score_matrix(mine)
    out = {}
    for name, _, kind in strata:
        labels = ids.get(name, {})
        oracle = ceiling(labels, kind)  # roles, never ids: the floor and the oracle normalising this kind
        low = next((label for label, pid in sorted(labels.items()) if is_floor(pid)), None)
        worlds = (sorted(set(table.values(name, oracle, measure)) & set(table.values(name, low, measure)))
                  if oracle and low else [])
        policies = table.policies(name)
        runs = {p: table.runs(name, p, measure, worlds) for p in policies}
        oracles = {p for p in policies if declared(labels[p], "clairvoyant") is True}
        out[name] = (policies, worlds, runs, oracle, low, oracles)
    return out


def verdicts(rows: list[dict], strata: list[tuple[str, str, str]], confidence: float = 0.95, seed: int = 0,
             measure: str = "final", n_boot: int = agg.N_BOOT) -> dict:
    """Everything the aggregate section shows: per-policy aggregates, P(A > B), profiles,
    and notes (left-out datasets, policies absent from some). A trained policy's replicates
    are its runs (rliable's layout: runs x tasks, with test worlds as the tasks)."""
    built = matrices(rows, strata, measure)
    used = {k: v for k, v in built.items() if v[3] is not None and v[1]}
    notes = [f"{k}: left out (no {'random' if v[3] else 'oracle'} episodes to normalise by)"
             for k, v in built.items() if k not in used]
    policies = sorted({p for v in used.values() for p in v[0]} - {p for v in built.values() for p in v[5]})
    raw, normal = [], []
    for name, (present, worlds, runs, oracle, random, _) in used.items():
        full = [runs[p] if p in present else np.full((1, len(worlds)), np.nan) for p in policies]
        low, high = runs[random][0], runs[oracle][0]
        raw.append(full)
        normal.append([agg.normalized(r, low[None, :], high[None, :]) for r in full])
        missing = [p for p in policies if p not in present]
        if missing:
            notes.append(f"{name}: {', '.join(missing)} did not run there (their aggregates leave it out)")
    notes += _apart(policies, [v[0] for v in used.values()])
    replicated = sorted({p for v in used.values() for p, r in v[2].items() if len(r) > 1 and p in policies})
    if replicated:
        notes.append(f"{', '.join(replicated)}: several replicates (training seeds); their intervals resample "
                     "replicates within each dataset as well as worlds, and their scores pool every replicate")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a policy absent from a whole dataset
        return {"policies": policies, "datasets": list(used), "notes": notes, "measure": measure,
                "confidence": confidence, "n_boot": n_boot,
                "aggregates": agg.aggregates(normal, policies, confidence, n_boot, seed),
                "improvements": agg.improvements(raw, policies, confidence, n_boot, seed),
                "profiles": agg.profiles(normal, policies, TAUS, confidence, n_boot, seed)}


def _apart(policies: list[str], present: list[list[str]]) -> list[str]:
    """A note for each pair of policies that never ran on one dataset together: their
    aggregates rest on different datasets, and nothing pairs them."""
    notes = []
    for i, a in enumerate(policies):
        for b in policies[i + 1:]:
            if not any(a in names and b in names for names in present):
                notes.append(f"{a} and {b} never ran on a common dataset: they are not compared, and their "
                             "aggregates rest on different datasets")
    return notes


def _cell(value: tuple) -> str:
    point, lo, hi = value
    return "-" if not np.isfinite(point) else f"{point:.3f} [{lo:.3f}, {hi:.3f}]"


def aggregate_md(result: dict) -> str:
    what = describe(result["measure"])
    lines = [f"Normalised {what} over {len(result['datasets'])} dataset(s): (policy - random) / (oracle - random) "
             f"per test world; {result['confidence']:.0%} stratified bootstrap intervals ({result['n_boot']} draws, "
             "worlds resampled within datasets).", "",
             "| policy | scores (replicates x worlds) | mean | IQM | optimality gap |", "|---|---|---|---|---|"]
    for r in sorted(result["aggregates"], key=lambda r: -np.nan_to_num(r["iqm"][0], nan=-9)):
        lines.append(f"| {r['policy']} | {r['n']} | {_cell(r['mean'])} | {_cell(r['iqm'])} | "
                     f"{_cell(r['optimality_gap'])} |")
    lines += ["", "Probability of improvement P(row > column): per dataset the share of test worlds on which "
              "the row scores more (ties one half), averaged over datasets.", "",
              "| P(row > column) | " + " | ".join(result["policies"]) + " |",
              "|---|" + "---|" * len(result["policies"])]
    table = {(r["a"], r["b"]): r for r in result["improvements"]}
    for a in result["policies"]:
        cells = ["-" if a == b else f"{table[(a, b)]['probability']:.2f} [{table[(a, b)]['ci_lo']:.2f}, "
                                    f"{table[(a, b)]['ci_hi']:.2f}]" for b in result["policies"]]
        lines.append(f"| {a} | " + " | ".join(cells) + " |")
    lines += [""] + [f"- {n}" for n in result["notes"]]
    return "\n".join(lines).rstrip() + "\n"


def aggregate_csv(result: dict) -> str:
    lines = ["kind,policy,other,n,value,ci_lo,ci_hi"]
    for r in result["aggregates"]:
        for name in agg.STATISTICS:
            lines.append(f"{name},{r['policy']},,{r['n']},{r[name][0]:.6f},{r[name][1]:.6f},{r[name][2]:.6f}")
    for r in result["improvements"]:
        lines.append(f"probability_of_improvement,{r['a']},{r['b']},,{r['probability']:.6f},{r['ci_lo']:.6f},"
                     f"{r['ci_hi']:.6f}")
    return "\n".join(lines) + "\n"


def aggregate_tex(result: dict) -> str:
    from .tables import _tex_escape

    lines = [r"\begin{tabular}{lrccc}", r"\toprule", r"Policy & Worlds & Mean & IQM & Optimality gap \\", r"\midrule"]
    for r in result["aggregates"]:
        lines.append(f"{_tex_escape(r['policy'])} & {r['n']} & " + " & ".join(
            _cell(r[k]).replace("[", "{[}").replace("]", "{]}") for k in agg.STATISTICS) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}",
              f"% normalised scores; {result['confidence']:.0%} stratified bootstrap intervals"]
    return "\n".join(lines) + "\n"


def plot_profiles(result: dict, styles: dict | None = None, ax=None):
    """Performance profiles with their bootstrap bands; returns the axes."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 4.0))
    for policy, (curve, lo, hi) in result["profiles"].items():
        style = styles.get(policy) if styles else None
        color = getattr(style, "color", None)
        ax.plot(TAUS, curve, label=policy, color=color, linestyle=getattr(style, "linestyle", "-"))
        ax.fill_between(TAUS, lo, hi, alpha=0.15, color=ax.lines[-1].get_color())
    ax.set_xlabel("normalised score threshold tau")
    ax.set_ylabel("share of test worlds scoring above tau")
    ax.set_ylim(-0.02, 1.02)
    if ax.lines:
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    else:
        ax.text(0.5, 0.5, "no dataset with an oracle and random to normalise by", ha="center", va="center",
                transform=ax.transAxes, color="#555")
    return ax


def plot_iqm(result: dict, styles: dict | None = None, ax=None):
    """Interval plot: each policy's IQM of normalised scores with its bootstrap interval
    (best at the top); returns the axes."""
    import matplotlib.pyplot as plt

    records = sorted((r for r in result["aggregates"] if np.isfinite(r["iqm"][0])), key=lambda r: r["iqm"][0])
    if ax is None:
        _, ax = plt.subplots(figsize=(6.0, 0.9 + 0.32 * max(len(records), 1)))
    for y, r in enumerate(records):
        point, lo, hi = r["iqm"]
        color = getattr((styles or {}).get(r["policy"]), "color", "C0")
        ax.plot([lo, hi], [y, y], color=color, linewidth=5, alpha=0.45, solid_capstyle="butt")
        ax.plot([point], [y], marker="|", markersize=14, color=color)
    ax.set_yticks(range(len(records)), [r["policy"] for r in records])
    ax.axvline(0.0, color="#999", linewidth=0.8)
    ax.axvline(1.0, color="#999", linewidth=0.8, linestyle="--")
    ax.set_xlabel(f"IQM of normalised scores ({result['confidence']:.0%} stratified bootstrap interval)")
    return ax


def plot_improvements(result: dict, ax=None):
    """The probability-of-improvement matrix P(row > column) as a heat map; returns the axes."""
    import matplotlib.pyplot as plt

    policies = result["policies"]
    table = {(r["a"], r["b"]): r["probability"] for r in result["improvements"]}
    matrix = np.array([[table.get((a, b), np.nan) for b in policies] for a in policies], float)
    if ax is None:
        size = 1.6 + 0.55 * max(len(policies), 1)
        _, ax = plt.subplots(figsize=(size + 1.2, size))
    if not policies:
        ax.text(0.5, 0.5, "no dataset with an oracle and random to normalise by", ha="center", va="center",
                transform=ax.transAxes, color="#555")
        return ax
    image = ax.imshow(matrix, vmin=0.0, vmax=1.0, cmap="RdBu")
    for i in range(len(policies)):
        for j in range(len(policies)):
            if np.isfinite(matrix[i, j]):
                ax.text(j, i, f"{matrix[i, j]:.2f}", ha="center", va="center", fontsize=7,
                        color="white" if abs(matrix[i, j] - 0.5) > 0.3 else "black")
    ax.set_xticks(range(len(policies)), policies, rotation=60, ha="right", fontsize=8)
    ax.set_yticks(range(len(policies)), policies, fontsize=8)
    ax.set_title("P(row > column) on a test world", fontsize=9)
    ax.figure.colorbar(image, ax=ax, fraction=0.046, pad=0.04)
    return ax


def save_plots(result: dict, out_dir, styles: dict | None = None) -> None:
    """`aggregate_profiles.png`, `aggregate_iqm.png` and `aggregate_improvement.png` in `out_dir`."""
    import matplotlib.pyplot as plt

    from .figures import save_figure

    for name, ax in (("profiles", plot_profiles(result, styles)), ("iqm", plot_iqm(result, styles)),
                     ("improvement", plot_improvements(result))):
        save_figure(ax.figure, out_dir / f"aggregate_{name}.png")
        plt.close(ax.figure)
