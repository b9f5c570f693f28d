"""Paired comparisons. Every policy runs on the same test worlds, so two policies are
compared by their per-world differences of final reward, paired by world id (never by
position): a Student-t interval on the differences, or a bootstrap that resamples world
ids. Per dataset: the learner of best validation score (chosen on the train split's
validation worlds, never on the test worlds) against every heuristic, the headroom (the best
oracle against `random`), and every pair the suite names under `report.compare`. Where a
belief-only reference runs (the hallucinating oracle), the gap between the clairvoyant
oracle and the learner is split in two: the best oracle against the reference (the
information the robot does not have) and the reference against the best learner (what
the learner's features do not express). Where
the headroom is below `SATURATED` the dataset is saturated: its comparisons say so in
place of a verdict (the statistical one kept in brackets).
Written as `compare.md`, `compare.csv` and `compare.tex`."""

from __future__ import annotations

import numpy as np

from ..errors import HarnessError
from ..seeding import derive_seed
from .scores import score_matrix
from . import stats
from .gaps import FEATURES, INFORMATION, LEARNER_VS, gap_md
from .stats import MEASURES, SATURATED, bootstrap_indices, describe, t_interval


REPLICATES_NOTE = (" Where a side has replicates (models trained with several seeds), the interval and p resample "
                   "its replicates as well as the worlds (a percentile bootstrap), and 'by replicate' gives how "
                   "many of its replicates, each against the other side's replicate mean, get each verdict.")


class ComparisonError(HarnessError):
    """Two policies named for a comparison did not run on the same test worlds."""


def paired(scores: dict, other: dict, confidence: float = 0.95, method: str = "t", seed: int = 0) -> dict:
    """Mean and CI of `scores[w] - other[w]` over world ids `w`; both must hold the same ids."""
    if set(scores) != set(other):
        raise ValueError(f"different test worlds ({len(scores)} and {len(other)}, "
                         f"{len(set(scores) ^ set(other))} not shared)")
    worlds = sorted(scores)
    differences = np.array([scores[w] - other[w] for w in worlds], float)
    if method == "bootstrap" and len(differences) > 1:
        means = differences[bootstrap_indices(len(differences), seed=seed)].mean(axis=1)
        alpha = (1 - confidence) / 2
        lo, hi = float(np.quantile(means, alpha)), float(np.quantile(means, 1 - alpha))
        p = float(min(1.0, 2 * min((means <= 0).mean(), (means >= 0).mean())))  # two-sided, percentile
    else:
        lo, hi = t_interval(differences, confidence)
        p = _t_p_value(differences)
    verdict = "better" if lo > 0 else ("worse" if hi < 0 else "inconclusive")
    return {"n": len(worlds), "mean": float(differences.mean()), "ci_lo": lo, "ci_hi": hi, "verdict": verdict,
            "p": p}


def paired_runs(a: np.ndarray, b: np.ndarray, confidence: float = 0.95, method: str = "t", seed: int = 0) -> dict:
    """`paired` for policies with replicates: `a`, `b` are (n_replicates, n_worlds) scores
    over the same worlds. The interval resamples both levels (`stats.drawn`): one draw of
    worlds shared by a and b, and each one's replicates by a draw of its own, whatever
    `method` says; p is the bootstrap's two-sided percentile p. `replicates` is the number
    of replicates of the side that has more (a's where equal), and `better_on` / `worse_on`
    how many of them, each alone against the other side's replicate mean, get that verdict
    (`paired` under `method`)."""
    worlds = bootstrap_indices(a.shape[1], seed=seed)
    draws = stats.nan_means(stats.drawn(a, worlds, bootstrap_indices(len(a), len(worlds), derive_seed(seed, "a")))
                            - stats.drawn(b, worlds, bootstrap_indices(len(b), len(worlds), derive_seed(seed, "b"))))
    lo, hi = stats.percentile(draws, confidence)
    differences = stats.replicate_means(a)[0] - stats.replicate_means(b)[0]
    mean = float(np.nanmean(differences))
    # two-sided, counting the observed difference as a draw: never 0 from finitely many draws
    p = float(min(1.0, 2 * (min((draws <= 0).sum(), (draws >= 0).sum()) + 1) / (len(draws) + 1)))
    verdict = "better" if lo > 0 else ("worse" if hi < 0 else "inconclusive")
    alone = [paired(*pair, confidence, method, derive_seed(seed, "replicate", k))
             for k, pair in enumerate(_one_replicate_each(a, b))]
    return {"n": int(np.isfinite(differences).sum()), "mean": mean, "ci_lo": lo, "ci_hi": hi, "verdict": verdict,
            "p": p, "replicates": len(alone), "better_on": sum(r["verdict"] == "better" for r in alone),
            "worse_on": sum(r["verdict"] == "worse" for r in alone)}


def _one_replicate_each(a: np.ndarray, b: np.ndarray):
    """({world: a}, {world: b}) per replicate of the side with more replicates (a's where
    equal), the other side as its replicate mean, over the worlds both ran."""
    mean_a, mean_b = stats.replicate_means(a)[0], stats.replicate_means(b)[0]
    for k in range(max(len(a), len(b))):
        left, right = (a[k], mean_b) if len(a) >= len(b) else (mean_a, b[k])
        ok = np.isfinite(left) & np.isfinite(right)
        yield dict(enumerate(left[ok])), dict(enumerate(right[ok]))


def _t_p_value(differences: np.ndarray) -> float:
    """Two-sided one-sample t-test p-value of mean 0 (0 or 1 where the differences do not vary)."""
    if len(differences) < 2:
        return 1.0
    sd = float(differences.std(ddof=1))
    if sd == 0.0:
        return 1.0 if float(differences.mean()) == 0.0 else 0.0
    from scipy.special import stdtr  # the t distribution's CDF, which scipy.stats.ttest_1samp evaluates;
    # scipy.stats itself takes most of a second to import

    n = len(differences)
    t = float(differences.mean()) / (sd / np.sqrt(n))
    return float(min(1.0, 2.0 * stdtr(n - 1, -abs(t))))


def holm_verdicts(records: list[dict], confidence: float) -> list[dict]:
    """Each record with `p_holm` (Holm's adjustment over the table's comparisons: its family)
    and `verdict_holm` (better / worse where the adjusted p is below 1 - confidence)."""
    from .aggregate import holm

    p_values = [r.get("p", float("nan")) if r["n"] else float("nan") for r in records]
    adjusted = holm(p_values)
    out = []
    for r, q in zip(records, adjusted):
        if not np.isfinite(q):
            verdict = "-"
        elif str(r["verdict"]).startswith("saturated"):
            verdict = "saturated: no verdict"
        else:
            verdict = ("better" if r["mean"] > 0 else "worse") if q < 1 - confidence else "inconclusive"
        out.append(dict(r, p=r.get("p", float("nan")), p_holm=float(q), verdict_holm=verdict))
    return out


def best_by_mean(scores: dict, members) -> str | None:
    """The member of `scores` ({policy: {world: final reward}}) with the best mean."""
    means = {p: np.mean(list(scores[p].values())) for p in members if scores.get(p)}
    return max(means, key=means.get) if means else None


def chosen_learner(scores: dict, learners, validation: dict) -> tuple[str | None, str]:
    """The learner a dataset's learner-vs-heuristic rows are about, and how it was chosen:
    the best validation score (`validation`: {policy: score on its training's validation
    worlds, from the train split}), else (no learner has one) the best test mean."""
    scored = {p: validation[p] for p in learners if scores.get(p) and p in validation}
    if scored:
        return max(scored, key=scored.get), "validation"
    return best_by_mean(scores, learners), "test mean"


def pair_of(matrix, scores: dict, dataset: str, a: str, b: str, confidence: float, method: str, seed: int,
            measure: str) -> dict:
    """The paired comparison of `a` with `b` on `dataset` (`paired`, or `paired_runs` where a
    side has replicates); raises ValueError where their test worlds differ."""
    pair_seed = derive_seed(seed, "compare", dataset, a, b)
    record = paired(scores[a], scores[b], confidence, method, pair_seed)  # the worlds checked
    worlds = sorted(scores[a])
    runs_a, runs_b = matrix.runs(dataset, a, measure, worlds), matrix.runs(dataset, b, measure, worlds)
    if len(runs_a) > 1 or len(runs_b) > 1:
        record.update(paired_runs(runs_a, runs_b, confidence, method, pair_seed))
    return record


def leads(matrix, records, datasets, reference=(), confidence=0.95, method="t", seed=0,
          measure: str = "final") -> dict:
    """Per dataset, (the best median's policy, the runner-up's, whether the best leads): the
    policies not in `reference`, the best leading where its paired comparison with the
    runner-up excludes 0 (as `comparisons` pairs them, unadjusted: it decides what a table
    shows in bold, not a verdict). A dataset of one such policy has it leading alone."""
    out = {}
    for dataset in datasets:
        ranked = sorted((r for r in records if r["dataset"] == dataset and r["policy"] not in reference),
                        key=lambda r: -r["median"])
        if not ranked:
            continue
        best = ranked[0]["policy"]
        if len(ranked) == 1:
            out[dataset] = (best, None, True)
            continue
        second = ranked[1]["policy"]
        scores = matrix.by_policy(dataset, measure)
        try:
            verdict = pair_of(matrix, scores, dataset, best, second, confidence, method, seed, measure)["verdict"]
        except (ValueError, KeyError):
            verdict = "incomplete"
        out[dataset] = (best, second, verdict == "better")
    return out


def comparisons(rows, datasets: list[str], styles: dict, named=(), confidence=0.95, method="t", seed=0,
                absent=None, strict: bool = True, measure: str = "final", validation=None) -> list[dict]:
    """One record per (dataset, pair): what, a, b, n, mean, ci_lo, ci_hi, verdict (a vs b).
    The learner of best validation score (`validation`: {dataset: {policy: score}}) is
    compared with every heuristic (`chosen_learner`); its record's `chosen_by` says how it
    was chosen. A named pair whose test worlds differ raises `ComparisonError`; an automatic
    one is recorded as incomplete. `absent` ({dataset: policies}) names the policies a suite
    does not run on a dataset (a policy's `datasets`): named pairs with one of them are
    skipped there. With `strict` off, named pairs are recorded as incomplete too."""
    absent = absent or {}
    matrix = score_matrix(rows)
    out = []
    for dataset in datasets:
        scores = matrix.by_policy(dataset, measure)
        of_kind = lambda kind: [p for p in styles if styles[p].kind == kind]  # noqa: E731
        pairs = []
        learner, chosen_by = chosen_learner(scores, of_kind("learner"), (validation or {}).get(dataset, {}))
        if learner:
            pairs += [(LEARNER_VS, learner, h, False) for h in of_kind("heuristic") if scores.get(h)]
        oracle = best_by_mean(scores, of_kind("oracle"))
        floor = next((p for p in styles if styles[p].floor and scores.get(p)), None)
        if oracle and floor:
            pairs.append(("headroom", oracle, floor, False))
        reference = best_by_mean(scores, of_kind("reference"))
        if reference and oracle:
            pairs.append((INFORMATION, oracle, reference, False))
        if reference and learner:
            pairs.append((FEATURES, reference, learner, False))
        pairs += [("named", a, b, strict) for a, b in named if not {a, b} & set(absent.get(dataset, ()))]
        for what, a, b, refuse in pairs:
            record = {"dataset": dataset, "what": what, "a": a, "b": b}
            if what in (LEARNER_VS, FEATURES):
                record["chosen_by"] = chosen_by
            try:
                if not scores.get(a) or not scores.get(b):
                    raise ValueError("no stored episodes for " + (a if not scores.get(a) else b))
                record.update(pair_of(matrix, scores, dataset, a, b, confidence, method, seed, measure))
            except ValueError as exc:
                if refuse:
                    raise ComparisonError(f"report.compare: cannot pair {a!r} with {b!r} on {dataset!r}: {exc}") \
                        from None
                record.update({"n": 0, "mean": float("nan"), "ci_lo": float("nan"), "ci_hi": float("nan"),
                               "verdict": f"incomplete ({exc})", "p": float("nan")})
            out.append(record)
        room = next((r for r in out if r["dataset"] == dataset and r["what"] == "headroom" and r["n"]), None)
        if room is not None and MEASURES[measure].share and room["mean"] < SATURATED:
            # random is within a few points (of a share) of the oracle
            for r in out:
                if r["dataset"] == dataset and r["what"] != "headroom" and r["n"]:
                    r["verdict"] = f"saturated: no verdict ({r['verdict']})"
    return holm_verdicts(out, confidence)


def headroom(records: list[dict]) -> dict:
    """{dataset: the headroom record} of `comparisons`' output."""
    return {r["dataset"]: r for r in records if r["what"] == "headroom" and r["n"]}


def by_replicate(r: dict) -> tuple[int, int, int]:
    """(replicates, better on, worse on) of a comparison record (1 and its own verdict where
    neither side has replicates)."""
    if "replicates" in r:
        return r["replicates"], r["better_on"], r["worse_on"]
    return 1, int(r["verdict"] == "better"), int(r["verdict"] == "worse")


def _replicate_cell(r: dict) -> str:
    count, better, worse = by_replicate(r)
    if count == 1 or not r["n"]:
        return "-"
    return f"better on {better} of {count}" + (f", worse on {worse}" if worse else "")


def compare_csv(records) -> str:
    lines = ["dataset,comparison,a,b,n,mean_difference,ci_lo,ci_hi,verdict,p,p_holm,verdict_holm,replicates,"
             "better_on,worse_on"]
    for r in records:
        count, better, worse = by_replicate(r)
        lines.append(f"{r['dataset']},{r['what']},{r['a']},{r['b']},{r['n']},{r['mean']:.6f},{r['ci_lo']:.6f},"
                     f"{r['ci_hi']:.6f},{r['verdict']},{r['p']:.6f},{r['p_holm']:.6f},{r['verdict_holm']},"
                     f"{count},{better},{worse}")
    return "\n".join(lines) + "\n"


def compare_md(records, confidence, measure: str = "final") -> str:
    chosen = {r["chosen_by"] for r in records if r["what"] == LEARNER_VS}
    how = ("" if not chosen else " 'learner vs heuristic': the learner of best validation score (on its training's "
           "validation worlds, from the train split) against every heuristic"
           + ("" if chosen == {"validation"} else "; where no learner has a validation score, the best by test mean")
           + ".")
    lines = [f"Paired differences of {describe(measure)} (a minus b) over the test worlds both ran, paired by world id; "
             f"{confidence:.0%} CI. better / worse: the interval excludes 0. Holm: the verdict after Holm's "
             f"adjustment for the {sum(1 for r in records if r['n'])} comparisons of this table (the family), at "
             f"level {1 - confidence:.2g}." + how + (REPLICATES_NOTE if any(by_replicate(r)[0] > 1 for r in records) else ""),
             "", "| dataset | comparison | a | b | n | a - b | CI | verdict | Holm p | Holm verdict | by replicate |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in records:
        cell = f"[{r['ci_lo']:+.3f}, {r['ci_hi']:+.3f}]" if r["n"] else "-"
        mean = f"{r['mean']:+.3f}" if r["n"] else "-"
        holm_p = f"{r['p_holm']:.3g}" if r["n"] else "-"
        lines.append(f"| {r['dataset']} | {r['what']} | {r['a']} | {r['b']} | {r['n']} | {mean} | {cell} | "
                     f"{r['verdict']} | {holm_p} | {r['verdict_holm']} | {_replicate_cell(r)} |")
    gaps = gap_md(records)
    return "\n".join(lines) + "\n" + ("\n" + gaps if gaps else "")


def compare_tex(records, confidence) -> str:
    from .tables import _tex_escape

    lines = [r"\begin{tabular}{lllllrcl}", r"\toprule",
             r"Dataset & Comparison & a & b & n & $a-b$ & CI & Verdict \\", r"\midrule"]
    for r in records:
        cell = f"[{r['ci_lo']:+.3f}, {r['ci_hi']:+.3f}]" if r["n"] else "--"
        mean = f"{r['mean']:+.3f}" if r["n"] else "--"
        lines.append(" & ".join(_tex_escape(str(x)) for x in (r["dataset"], r["what"], r["a"], r["b"], r["n"]))
                     + f" & {mean} & {cell} & {_tex_escape(r['verdict'])}" + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}",
              f"% paired by test world id; {confidence:.0%} CI of the mean difference"]
    return "\n".join(lines) + "\n"
