"""The comparison tables: one record per (dataset, policy) over the test worlds, written
as `table.csv`, `table.md` and `table.tex` (rows datasets, columns policies, cells the CI
of the final cumulative reward, best median in bold)."""

from __future__ import annotations

import numpy as np

from ..seeding import derive_seed
from .scores import score_matrix
from .stats import (MEASURES, SATURATED, bootstrap_indices, describe, drawn, nan_means, percentile, replicate_means,
                    summarize)


def summary_table(rows, datasets: list[str], policies: list[str], confidence: float = 0.95,
                  method: str = "t", seed: int = 0, measure: str = "final") -> list[dict]:
    """One record per (dataset, policy) over the test worlds (`rows`: the store's rows or
    their `ScoreMatrix`); intervals are clipped to the measure's bounds ([0, 1] for a share,
    as the cumulative reward is). The bootstrap is stratified by dataset and paired across policies by world id:
    within a dataset, one draw of world ids (from a generator seeded by the root seed and the
    dataset name) resamples every policy, each over the drawn worlds it ran. A policy of
    several replicates is resampled at two levels (its replicates, with a generator of its
    own, and the shared worlds) whatever `method` says; its record has each replicate's
    mean (`replicate_means`) beside the interval."""
    scores = score_matrix(rows)
    bounds = MEASURES[measure].bounds
    out = []
    for dataset in datasets:
        worlds = scores.worlds(dataset)
        if not worlds:
            continue
        dataset_seed = derive_seed(seed, "bootstrap", dataset)
        indices = None
        for policy in policies:
            runs = scores.runs(dataset, policy, measure, worlds)
            column = scores.column(dataset, policy, measure, worlds)
            present = ~np.isnan(column)
            if not present.any():
                continue
            record = summarize(column[present], confidence, "t")
            if method == "bootstrap" or len(runs) > 1:
                indices = bootstrap_indices(len(worlds), seed=dataset_seed) if indices is None else indices
                record["ci_lo"], record["ci_hi"] = resampled_interval(runs, indices, confidence,
                                                                     derive_seed(dataset_seed, "replicates", policy))
            record["replicate_means"] = [float(np.nanmean(run)) for run in runs]
            record["final_mean"] = float(np.mean(list(scores.values(dataset, policy, "final").values())))
            record["auc_mean"] = float(np.mean(list(scores.values(dataset, policy, "auc").values())))
            # a measure's values lie in its bounds (a share in [0, 1]): so does its interval
            record["ci_lo"], record["ci_hi"] = max(record["ci_lo"], bounds[0]), min(record["ci_hi"], bounds[1])
            out.append({"dataset": dataset, "policy": policy, **record})
    return out


def resampled_interval(runs: np.ndarray, indices: np.ndarray, confidence: float, seed: int) -> tuple[float, float]:
    """Percentile interval of the mean of `runs` ((n_replicates, n_worlds), NaN where an
    episode is missing) under the shared draws `indices` of world positions and, with
    several replicates, draws of replicate positions seeded by `seed`: each draw's mean over
    the drawn worlds the policy ran of its per-world mean over the drawn replicates."""
    column = replicate_means(runs)[0]
    if np.isfinite(column).sum() < 2 and len(runs) < 2:
        value = float(np.nanmean(column))
        return value, value
    replicates = bootstrap_indices(len(runs), len(indices), seed) if len(runs) > 1 else None
    return percentile(nan_means(drawn(runs, indices, replicates)), confidence)


def _best(records, dataset, reference=()):
    """The policy of best median on `dataset` among those not in `reference` (the oracles)."""
    candidates = [r for r in records if r["dataset"] == dataset and r["policy"] not in reference]
    return max(candidates, key=lambda r: r["median"])["policy"] if candidates else None


def table_csv(records) -> str:
    """`table.csv`: a record per cell; `replicates` and the least and greatest replicate
    mean (for an untrained policy: 1 and its mean); `visible_share`, the dataset's mean
    share of the target surface that some node sees (nan: not kept with its episodes)."""
    lines = ["dataset,policy,n,mean,median,ci_lo,ci_hi,final_mean,auc_mean,replicates,replicate_min,replicate_max,"
             "visible_share"]
    for r in records:
        spread = r.get("replicate_means") or [r["mean"]]
        lines.append(f"{r['dataset']},{r['policy']},{r['n']},{r['mean']:.6f},{r['median']:.6f},"
                     f"{r['ci_lo']:.6f},{r['ci_hi']:.6f},{r['final_mean']:.6f},{r['auc_mean']:.6f},"
                     f"{len(spread)},{min(spread):.6f},{max(spread):.6f},{r.get('visible_share', float('nan')):.6f}")
    return "\n".join(lines) + "\n"


REPLICATES_NOTE = (" `(k seeds: lo-hi)`: a trained policy of k replicates (models trained with k seeds); its "
                   "interval resamples replicates and test worlds, lo-hi the least and greatest replicate mean.")


def replicated(records) -> bool:
    return any(len(r.get("replicate_means", ())) > 1 for r in records)


INCOMPLETE_NOTE = " `(n/N)`: only n of the N planned test worlds are stored (run the suite again)."


def incomplete(records) -> list[dict]:
    """The records of cells with fewer episodes stored than planned."""
    return [r for r in records if r["n"] < r.get("planned", r["n"])]


TIE_NOTE = " `(tie)`: the two best medians, whose paired comparison does not exclude 0: neither is in bold."


def _rows_of_cells(records, datasets, policies, bold, missing, reference=(), headroom=None, lead=None,
                   measure: str = "final"):
    """(dataset, [cell text per policy]) per dataset: the CI `[lo, hi]`, the best median
    among the policies not in `reference` wrapped by `bold` (with `lead`, `compare.leads`:
    only where it leads the runner-up; else both marked as a tie), `missing` where a policy
    has no result; with `headroom` ({dataset: record}), one more cell: its CI."""
    lookup = {(r["dataset"], r["policy"]): r for r in records}
    for dataset in datasets:
        best, tied = _best(records, dataset, reference), ()
        if lead is not None and dataset in lead and not lead[dataset][2]:
            best, tied = None, lead[dataset][:2]
        texts = []
        for policy in policies:
            record = lookup.get((dataset, policy))
            if record is None:
                texts.append(missing)
                continue
            text = f"[{record['ci_lo']:.3f}, {record['ci_hi']:.3f}]"
            if record["n"] < record.get("planned", record["n"]):
                text += f" ({record['n']}/{record['planned']})"  # an incomplete cell says so
            spread = record.get("replicate_means", ())
            if len(spread) > 1:  # the spread across training seeds, beside the interval
                text += f" ({len(spread)} seeds: {min(spread):.3f}-{max(spread):.3f})"
            if policy in tied:
                text += " (tie)"
            texts.append(bold(text) if policy == best else text)
        if headroom is not None:
            room = headroom.get(dataset)
            text = missing if room is None else f"[{room['ci_lo']:.3f}, {room['ci_hi']:.3f}]"
            if room is not None and MEASURES[measure].share and room["mean"] < SATURATED:
                text += " saturated"
            texts.append(text)
        yield dataset, texts


def _what(reference, policy) -> str:
    """What a reference column is: `reference` maps labels to it (a plain set: clairvoyant)."""
    return reference.get(policy, "clairvoyant") if isinstance(reference, dict) else "clairvoyant"


def _header(policies, reference, headroom):
    names = [p + (f" ({_what(reference, p)})" if p in reference else "") for p in policies]
    return names + (["headroom"] if headroom is not None else [])


def _ties(lead) -> bool:
    return lead is not None and any(not leading for _, _, leading in lead.values())


def table_md(records, datasets, policies, confidence, reference=(), headroom=None, measure="final",
             lead=None) -> str:
    names = _header(policies, reference, headroom)
    head = "| dataset | " + " | ".join(names) + " |"
    rule = "|---|" + "---|" * len(names)
    only_clairvoyant = all(_what(reference, p) == "clairvoyant" for p in reference)
    note = "best median in bold" + ((" among the policies that do not see the world" if only_clairvoyant else
                                     " among the competing policies (not the references)") if reference else "")
    if lead is not None:
        note += ", where its paired comparison with the runner-up excludes 0"
    if headroom is not None:
        note += (f"; headroom: oracle minus random, paired by test world (saturated: mean below {SATURATED:.2f}, "
                 "where no comparison means much)")
    lines = [f"{describe(measure).capitalize()} on the test worlds, {confidence:.0%} CI `[lo, hi]`; {note}."
             + (INCOMPLETE_NOTE if incomplete(records) else "") + (REPLICATES_NOTE if replicated(records) else "")
             + (TIE_NOTE if _ties(lead) else ""),
             "", head, rule]
    for dataset, texts in _rows_of_cells(records, datasets, policies, lambda t: f"**{t}**", "-", reference, headroom,
                                         lead, measure):
        lines.append(f"| {dataset} | " + " | ".join(texts) + " |")
    return "\n".join(lines) + "\n"


def _tex_escape(text: str) -> str:
    return text.replace("\\", r"\textbackslash{}").replace("_", r"\_").replace("&", r"\&").replace("%", r"\%")


def table_tex(records, datasets, policies, confidence, reference=(), headroom=None, measure="final",
              lead=None) -> str:
    competing = [p for p in policies if p not in reference]
    oracles = [p for p in policies if p in reference]
    extra = ["headroom"] if headroom is not None else []
    spec = "l" + "c" * len(competing) + ("|" + "c" * len(oracles) if oracles else "") + ("|c" if extra else "")
    lines = [r"\begin{tabular}{" + spec + "}", r"\toprule"]
    if oracles:
        group = "clairvoyant reference" if all(_what(reference, p) == "clairvoyant" for p in oracles) else "references"
        lines.append(r" & \multicolumn{%d}{c}{without the world} & \multicolumn{%d}{c}{%s}"
                     % (len(competing), len(oracles), group) + (" & " if extra else "") + r" \\")
    lines += ["Dataset & " + " & ".join(_tex_escape(p) for p in competing + oracles + extra) + r" \\", r"\midrule"]
    ordered = competing + oracles
    for dataset, texts in _rows_of_cells(records, datasets, ordered, lambda t: r"\textbf{" + t + "}", "--", reference,
                                         headroom, lead, measure):
        lines.append(_tex_escape(dataset) + " & " + " & ".join(texts) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}",
              f"% cells: {confidence:.0%} CI of the {describe(measure)} on the test worlds; "
              "bold: best median" + (" without the world" if reference else "")
              + (", where it leads the runner-up (paired CI excludes 0); (tie): the two best do not" if lead is not None
                 else "")
              + ("; headroom: oracle minus random, paired by test world" if extra else "")]
    return "\n".join(lines) + "\n"
