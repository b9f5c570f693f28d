"""Write docs/results/paper/CLAIMS.md: each claim of the paper's results section, checked
against the reports of the paper suites (docs/results/paper/<suite>/scores.csv, every test
episode's score, written by each report) by paired differences of final reward over the
test worlds (paired by world id, 95% Student-t CI); and, where the hallucinating oracle
ran, how much of the clairvoyant oracle's lead over the best learner is information and
how much is features. A dataset whose headroom (best oracle minus random) is below 0.10 is
saturated: no verdict there.

    .venv/bin/python scripts/claims.py [--reports docs/results/paper] [--out docs/results/paper/CLAIMS.md]

The numbers come from the reports; the notes (the likeliest reason where a claim does not
hold) are in NOTES below, written after reading the numbers."""

from __future__ import annotations

import argparse
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
HEURISTICS = ("average_entropy", "occlusion_aware", "unobserved_voxel", "unobserved_entropy", "rear_side_voxel",
              "rear_side_entropy")
ORACLES = ("oracle_greedy", "oracle_gcb")
REFERENCES = ORACLES + ("oracle_hallucinating",)


def report_dir(reports: Path, suite: str) -> Path:
    """A paper suite's report folder: `paper_fig3_2d` -> `<reports>/fig3_2d`."""
    return reports / suite.removeprefix("paper_")


class Scores(dict):
    """A policy's {world: score} on one dataset (its replicate mean per world), with
    `runs`, its (n_replicates, n_worlds) scores over the sorted worlds."""

    runs = None


class Dataset(dict):
    """{policy: Scores} of one dataset, with `validation`: {policy: its score on the
    validation worlds of its training or tuning (from the train split; the mean over its
    replicates)}, from the report's manifest."""

    validation: dict = {}


def validation_of(report: Path) -> dict:
    """{dataset: {policy: validation score}} from a report's manifest.json ({} without one)."""
    import json

    from harness.reporting.manifest import validation_scores

    path = report / "manifest.json"
    if not path.exists():
        return {}
    trainings = []
    for key, record in json.loads(path.read_text()).get("training", {}).items():
        policy, dataset = key.split("#")[0].split("@")
        trainings.append({**record, "policy": policy, "dataset": dataset})
    return validation_scores(trainings)


def scores(reports: Path, suite: str) -> dict:
    """{dataset: Dataset} of a suite's test episodes ({} if its report has no scores.csv)."""
    from harness.reporting.scores import read_scores

    path = report_dir(reports, suite) / "scores.csv"
    if not path.exists():
        return {}
    matrix = read_scores(path)
    validation = validation_of(path.parent)
    out: dict = {}
    for dataset, policy in sorted(matrix.scores):
        cell = Scores(matrix.values(dataset, policy))
        cell.runs = matrix.runs(dataset, policy, "final", sorted(cell))
        if dataset not in out:
            out[dataset] = Dataset()
            out[dataset].validation = validation.get(dataset, {})
        out[dataset][policy] = cell
    return out


def _validated(data: dict, members) -> list:
    """The members that ran on `data`'s dataset where every one of them has a validation
    score, else []."""
    ran = [m for m in members if data.get(m)]
    scored = getattr(data, "validation", {})
    return ran if all(m in scored for m in ran) else []


def best(data: dict, members) -> str | None:
    """The member of best validation score where every member that ran has one (chosen on
    the train split, never on the test worlds; `chosen_on` says which), else the member of
    best test mean."""
    from harness.reporting.compare import best_by_mean

    ran = _validated(data, members)
    return max(ran, key=data.validation.get) if ran else best_by_mean(data, members)


def chosen_on(data: dict, members) -> str:
    """How `best(data, members)` chose: "validation" or "test mean"."""
    return "validation" if _validated(data, members) else "test mean"


def compare(data: dict, a: str, b: str) -> dict | None:
    """a - b paired by world (the harness's `paired`); where a side has replicates, over
    both levels (`paired_runs`), with how many of its replicates get each verdict."""
    from harness.reporting.compare import paired, paired_runs

    if a not in data or b not in data or set(data[a]) != set(data[b]):
        return None
    runs_a, runs_b = data[a].runs, data[b].runs
    if runs_a is not None and runs_b is not None and (len(runs_a) > 1 or len(runs_b) > 1):
        return paired_runs(runs_a, runs_b, seed=2017)
    return paired(data[a], data[b])


def headroom(data: dict) -> dict | None:
    oracle = best(data, ORACLES)
    return compare(data, oracle, "random") if oracle and "random" in data else None


def verdict(result: dict | None, room: dict | None) -> str:
    if result is None:
        return "not run"
    if room is not None and room["mean"] < 0.10:
        return "saturated: no verdict"
    count = result.get("replicates", 1)
    alone = {"better": result.get("better_on", 1), "worse": result.get("worse_on", 1)}.get(result["verdict"], 0)
    if count > 1 and result["verdict"] != "inconclusive" and 2 * alone <= count:  # held by a minority of retrains
        return f"inconclusive ({result['verdict']} with {alone} of {count} replicates alone)"
    return {"better": "reproduced", "worse": "not reproduced (reversed)",
            "inconclusive": "inconclusive"}[result["verdict"]]


def cell(result: dict | None) -> str:
    if result is None:
        return "-"
    text = f"{result['mean']:+.3f} [{result['ci_lo']:+.3f}, {result['ci_hi']:+.3f}] (n={result['n']})"
    if result.get("replicates", 1) > 1:
        text += (f", better on {result['better_on']} of {result['replicates']} replicates"
                 + (f", worse on {result['worse_on']}" if result["worse_on"] else ""))
    return text


# (claim id, the paper's claim, [(suite, dataset, a, b)]); a or b "best_heuristic" / "best_other_heuristic"
CLAIMS = [
    ("agg_vs_ft", "RewardAgg beats RewardFT (Fig. 3)",
     [("paper_fig3_2d", "parallel_lines", "reward_agg", "reward_ft"),
      ("paper_fig3_2d_t15", "parallel_lines", "reward_agg", "reward_ft"),
      ("paper_fig3_2d", "distributed_blocks", "reward_agg", "reward_ft")]),
    ("lines_rsv_ae", "Parallel lines: Rear Side Voxel beats Average Entropy",
     [("paper_fig3_2d", "parallel_lines", "rear_side_voxel", "average_entropy"),
      ("paper_fig3_2d_t15", "parallel_lines", "rear_side_voxel", "average_entropy")]),
    ("lines_agg_all", "Parallel lines: RewardAgg beats both (and every heuristic)",
     [("paper_fig3_2d", "parallel_lines", "reward_agg", "best_heuristic"),
      ("paper_fig3_2d_t15", "parallel_lines", "reward_agg", "best_heuristic")]),
    ("blocks_ae_rsv", "Distributed blocks: Average Entropy overtakes Rear Side Voxel",
     [("paper_fig3_2d", "distributed_blocks", "average_entropy", "rear_side_voxel")]),
    ("blocks_agg_all", "Distributed blocks: RewardAgg beats every heuristic",
     [("paper_fig3_2d", "distributed_blocks", "reward_agg", "best_heuristic")]),
    ("forest_ae_best", "Poisson forest: Average Entropy performs best (spectrum)",
     [(f"paper_spectrum_{d[-3:]}", d, "average_entropy", "best_other") for d in
      ("forest_2d_unc", "forest_2d_con", "forest_3d_unc", "forest_3d_con")]),
    ("desk_qval", "Budgeted desk: QvalAgg beats the motion-penalised heuristics",
     [("paper_desk_3d", "office_desk", "qval_agg", "best_heuristic"),
      ("paper_desk_3d_b4", "office_desk", "qval_agg", "best_heuristic"),
      ("paper_desk_3d_b4", "office_desk", "qval_agg_paper", "best_heuristic")]),
]
RPG_IG = {"paper_fig3_2d": "paper_fig3_2d_rpg_ig", "paper_spectrum_unc": "paper_spectrum_forest_rpg_ig",
          "paper_spectrum_con": "paper_spectrum_forest_rpg_ig"}
NOTES: dict[str, str] = {
    "gaps": ("where the hallucinating oracle is at least the learner, most of the unbudgeted lead is "
             "information (69% on the spectrum's 2D lines, where the feature gap, +0.009 [+0.002, +0.016], still "
             "excludes 0; 90% on its 3D blocks; at the paper's Fig. 3 scale, "
             "100 test worlds, reward_agg is level with the reference on the 2D lines, so the whole lead, "
             "+0.025 [+0.020, +0.029], is information) and about half of the budgeted one "
             "(51% on the 2D lines, 43% on the 3D blocks, 45% on the 3D lines): there a learner with better "
             "features can still gain, by up to the feature gap. On the budgeted 2D blocks qval_agg is level "
             "with the reference (-0.020 [-0.047, +0.010]), so the lead there is information. Elsewhere the reference is below the learner "
             "and splits nothing: a bank of 50 train worlds holds no close neighbour of a world made of many "
             "independently placed objects (forest, blocks in 2D, the desk's objects), so its posterior plans "
             "for the wrong world (docs/reference-results.md). On the desks the learner is level with the "
             "clairvoyant GCB oracle itself, so the split says little there."),
    "agg_vs_ft": "reproduced by a sliver on the lines and not on the blocks: at 5 replicates each, on the lines "
                 "RewardAgg is +0.003 [+0.000, +0.007] ahead (better with 3 of its 5 replicates alone; "
                 "inconclusive after Holm's adjustment over the report's 28 comparisons), on the blocks -0.000 "
                 "[-0.003, +0.002] (better with none); the T = 15 lines (one replicate) tie. Both imitate the same one-step greedy oracle on the "
                 "same features with about 6,000 labelled rows per iteration (Agg) or per step (FT); we found "
                 "no setting where the stationary policy gains. The paper gives no confidence interval for "
                 "this gap, so it may be within its noise as well.",
    "lines_rsv_ae": "reproduced at the paper's T = 30 (where the lines are near saturation: headroom 0.101) "
                    "and by a wide margin on the T = 15 variant (+0.096).",
    "lines_agg_all": "reproduced against the best heuristic (Rear Side Voxel), small at T = 30 (+0.008 "
                     "[+0.004, +0.013], better with each of its 5 replicates) and larger at T = 15 (+0.019, "
                     "one replicate).",
    "blocks_ae_rsv": "reversed with the default metric semantics (Average Entropy 0.034 below Rear Side "
                     "Voxel) and reproduced with Isler et al.'s (rpg_ig: +0.069 [+0.056, +0.083]): the verdict "
                     "depends on the definition. The default Average Entropy is a mean over every voxel a "
                     "view reads, so it favours views whose rays leave the map through unknown space (see "
                     "the forest note); Isler et al.'s code averages only over rays that end on an occupied "
                     "voxel, which is the version the paper's baselines used. But the flip comes mostly from Rear "
                     "Side Voxel falling (mean 0.915 -> 0.817; Average Entropy 0.881 -> 0.886): under rpg_ig "
                     "a voxel is occupied only above P_o = 0.8, which our sensor model (p_hit = 0.7) reaches "
                     "after two hits, so after one scan a surface still reads as unknown and Rear Side Voxel "
                     "finds few occupied voxels behind unknown ones.",
    "blocks_agg_all": "not reproduced: at 5 replicates RewardAgg is slightly below the best heuristic (Unobserved "
                      "Voxel, -0.004 [-0.007, -0.001]; worse with 2 of its 5 replicates alone, tied with the other "
                      "3, so the reversal itself does not hold across retraining), where one model had tied it (-0.002 [-0.005, +0.001]); it beats Rear Side Voxel "
                      "(+0.012) and Average Entropy (+0.047) with every replicate (compare.md). The gap is small "
                      "against the blocks' headroom (0.229); the likeliest reason is the features: Unobserved "
                      "Voxel's count is the one-step gain the oracle labels, and the forest approximates it.",
    "forest_ae_best": "holds on none of the four forest settings: on the 2D budgeted forest, where Average "
                      "Entropy beat every other policy in the first spectrum run, the learners now beat it (the "
                      "best, -0.079 [-0.117, -0.042] for Average Entropy against it), and it stays the best "
                      "heuristic there. Why Average Entropy and Occlusion Aware fall to or "
                      "below random on the unbudgeted forests (scripts/investigate_forest.py, train worlds): "
                      "not a defect of the kernels (their values match the numpy reference and hand-derived "
                      "values in the tests) but the metrics as defined. Average Entropy is a mean over all "
                      "voxels a view reads, so views that look out of the forest into unknown space score "
                      "ln 2 per voxel, the maximum: on the 3D forest its chosen views have 73% of their rays "
                      "hitting nothing (random's: 61%); averaging over the rays that end on an occupied voxel "
                      "(rpg_ig) lifts it above random (0.558 against 0.487 on 10 train worlds). Occlusion "
                      "Aware sums visibility x entropy along each ray; a voxel seen free once keeps P_o = 0.4 "
                      "(H = 0.67 nats) and passes 0.6 of the visibility, so a ray through observed free space "
                      "is worth about 0.67 / 0.4 = 1.7 nats against about 2 ln 2 = 1.4 for a ray into unknown "
                      "space (transmittance 0.5): it prefers to look again through space already seen, which "
                      "in a sparse forest (85% of rays hit nothing in 2D) is most of every view (2D forest: "
                      "0.59 against random's 0.77; with p_miss = 0.2 still 0.63). Paired against random on "
                      "the test worlds: forest_3d_unc Average Entropy -0.029 [-0.087, +0.030], Occlusion Aware "
                      "-0.020 [-0.114, +0.075] (inconclusive); forest_2d_unc Occlusion Aware -0.149 "
                      "[-0.177, -0.121].",
    "desk_qval": ("the paper's setting (B = 12 m) is saturated: random reaches 0.935 and the GCB oracle 0.964 "
                 "(headroom 0.030), so no comparison there means much. On the B = 4 m variant (chosen on train "
                 "worlds for its headroom), with every learner trained with 5 seeds, qval_agg is ahead of the "
                 "penalised heuristic of best validation score (Average Entropy; each heuristic's lambda chosen on "
                 "validation worlds) by +0.087 [+0.074, +0.102] at the ladder's protocol (better with 5 of 5 "
                 "replicates) and +0.037 [+0.020, +0.056] at the paper's (0.872; 5 of 5), and ahead of the one of "
                 "best test mean (Occlusion Aware, the strictest opponent) by +0.080 [+0.069, +0.091] and +0.029 "
                 "[+0.014, +0.046] (4 of 5): reproduced both ways; at the ladder's "
                 "protocol it is level with the clairvoyant GCB oracle it imitates (0.922 against 0.923, "
                 "-0.001 [-0.010, +0.006]: an argmax over GCB's reward-to-go can match GCB's own plan). Its "
                 "single model had +0.084 [+0.072, +0.095] and +0.037 [+0.024, +0.049]. The earlier report of the "
                 "paper's protocol (+0.014 [-0.000, +0.028], inconclusive) came from a run whose code "
                 "revision its store did not record; its validation scores (0.847 at m = 20, 0.851 at m = 60) "
                 "are close to the re-run's (0.843, 0.887), which keeps m = 60 and gains +0.037: a "
                 "retraining's spread, like the spectrum's, is the likeliest reason for the difference."),
    "spectrum": ("from suites/paper/spectrum_unc.yaml, spectrum_con.yaml and spectrum_con_pairwise.yaml "
                 "(the spectrum's datasets and worlds; the last holds qval_agg at its package default, pairwise "
                 "labels, which the three-seed ladder chose on validation worlds, against the same tuned "
                 "heuristics, whose every test score is the same as in spectrum_con.yaml), every learner trained "
                 "with 5 seeds. At the package defaults the learner is better than the best heuristic on 9 of 14 "
                 "non-saturated datasets and worse on none: Hidden-Con 6 of 8 (tied on the 2D lines, +0.017 "
                 "[-0.007, +0.040], and the 3D blocks, +0.007 [-0.040, +0.054]; the 3D forest's +0.069 holds "
                 "with 3 of 5 replicates alone), Hidden-Unc 3 of 6 (the 2D lines, the 3D forest and the 3D "
                 "blocks; tied on the 2D blocks, the 2D forest and the 3D lines, where the ladder's reward_agg "
                 "rungs all score within 0.944-0.949 on validation: no training option it tried separates "
                 "them). Pairwise labels against the rank labels the one-seed ladder had chosen, on the same "
                 "test worlds, 5 seeds each: better on the 2D lines (+0.058 [+0.030, +0.089]), the 2D forest "
                 "(+0.059 [+0.036, +0.081]), the 2D blocks (+0.028 [+0.005, +0.053]) and the 3D blocks (+0.048 "
                 "[+0.001, +0.095]), level on the desks, the 3D forest and the 3D lines: where the ladder's "
                 "validation gain was largest. With rank labels the budgeted 2D lines were the one dataset "
                 "where every replicate was below the best heuristic (-0.041 [-0.076, -0.011]); a diagnosis on "
                 "validation worlds had found that learner travel-averse "
                 "(docs/results/paper/lines_budget_probe/PROBE.md), and the pairwise learner spends its budget "
                 "as the oracle does (travel by T/2 on validation 10.6 m against the GCB oracle's 10.8, rank "
                 "labels 9.3). The paper's protocol as first built, trained on the same worlds with 5 seeds, is "
                 "better on 1 of 6 Hidden-Unc datasets (the 3D forest; worse on the 2D blocks) and on none of the "
                 "8 Hidden-Con datasets (worse on 5): the training protocol the ladder chose on validation worlds "
                 "is what makes the learner competitive. ForwardTraining with the one-seed ladder's protocol is "
                 "better on 4 of 8 Hidden-Con datasets and worse on the 2D lines (qval_ft), and on 1 of 6 "
                 "Hidden-Unc datasets, worse on the 2D blocks (reward_ft)."),
}


def candidates(data: dict, a: str, b: str) -> list | None:
    """The policies `b` stands for when it names a choice ("best_heuristic", "best_other"), else None."""
    if b == "best_heuristic":
        return [h for h in HEURISTICS if h != a]
    if b == "best_other":  # the best other non-clairvoyant policy (heuristic or learner)
        return [p for p in data if p not in REFERENCES + (a, "random", "lawnmower")]
    return None


def resolve_b(data: dict, a: str, b: str) -> str | None:
    members = candidates(data, a, b)
    return b if members is None else best(data, members)


def named_b(data: dict, a: str, b: str, other: str | None) -> str:
    """`other` as the table shows it: with how it was chosen where `b` names a choice."""
    members = candidates(data, a, b)
    if other is None:
        return b
    return other if members is None else f"{other} ({chosen_on(data, members)})"


def claim_rows(reports: Path) -> list[str]:
    cache: dict = {}

    def data_of(suite):
        if suite not in cache:
            cache[suite] = scores(reports, suite)
        return cache[suite]

    lines = ["| claim | suite / dataset | a | b | a - b, 95% CI | headroom | verdict | with rpg_ig semantics |",
             "|---|---|---|---|---|---|---|---|"]
    for claim_id, text, checks in CLAIMS:
        for suite, dataset, a, b in checks:
            data = data_of(suite).get(dataset, {})
            other = resolve_b(data, a, b)
            result = compare(data, a, other) if other else None
            room = headroom(data)
            rpg = "-"
            if suite in RPG_IG and a not in data_of(RPG_IG[suite]).get(dataset, {}) and a in HEURISTICS:
                rpg = "not run"
            elif suite in RPG_IG and a in HEURISTICS:
                alt = data_of(RPG_IG[suite]).get(dataset, {})
                alt_b = resolve_b(alt, a, b if b != "best_other" else "best_heuristic")
                alt_result = compare(alt, a, alt_b) if alt_b else None
                rpg = f"{verdict(alt_result, headroom(alt))}: vs {alt_b} {cell(alt_result)}"
            room_text = "-" if room is None else f"{room['mean']:.3f} [{room['ci_lo']:.3f}, {room['ci_hi']:.3f}]"
            lines.append(f"| {text} | {suite} / {dataset} | {a} | {named_b(data, a, b, other)} | {cell(result)} | {room_text} | "
                         f"{verdict(result, room)} | {rpg} |")
    return lines


# the spectrum's learners per suite: {label: what it is}
SPECTRUM = {"paper_spectrum_unc": {"reward_agg": "the ladder's protocol, the package defaults",
                                   "reward_agg_paper": "the paper's protocol as first built",
                                   "reward_agg_extended": "the ladder's protocol with the extended features",
                                   "reward_ft": "ForwardTraining, package defaults"},
            "paper_spectrum_con": {"qval_agg": "the one-seed ladder's protocol, rank labels",
                                   "qval_agg_paper": "the paper's protocol as first built",
                                   "qval_ft": "ForwardTraining with the ladder's labels, labelled actions and "
                                              "features, k = 16"},
            "paper_spectrum_con_pairwise": {"qval_agg": "the three-seed ladder's protocol, pairwise labels, the "
                                                        "package defaults"}}
# the learner at the package defaults per half of the spectrum: the headline is about these
CURRENT = {"paper_spectrum_unc": "reward_agg", "paper_spectrum_con_pairwise": "qval_agg"}


def spectrum_rows(reports: Path) -> list[str]:
    """Per spectrum dataset: each learner against the best heuristic, and a tally per learner."""
    lines = ["| suite / dataset | learner | best heuristic | learner - heuristic, 95% CI | headroom | verdict |",
             "|---|---|---|---|---|---|"]
    tally: dict = {}
    current: dict = {}
    for suite, learners in SPECTRUM.items():
        data = scores(reports, suite)
        for dataset in sorted(data):
            heuristic = best(data[dataset], HEURISTICS)
            shown = f"{heuristic} ({chosen_on(data[dataset], HEURISTICS)})"
            room = headroom(data[dataset])
            if suite in CURRENT:
                current[dataset] = (data[dataset], CURRENT[suite])
            for learner in [p for p in learners if p in data[dataset]]:
                result = compare(data[dataset], learner, heuristic)
                found = verdict(result, room)
                counts = tally.setdefault((suite, learner), [0, 0, 0])
                if not found.startswith("saturated"):
                    counts[0] += found == "reproduced"
                    counts[1] += 1
                    counts[2] += found.startswith("not reproduced")
                room_text = "-" if room is None else f"{room['mean']:.3f}"
                lines.append(f"| {suite} / {dataset} | {learner} | {shown} | {cell(result)} | {room_text} | {found} |")
    lines.append("")
    for (suite, learner), (won, counted, lost) in tally.items():
        lines.append(f"- {learner} ({suite}: {SPECTRUM[suite][learner]}): better than the best heuristic on {won} "
                     f"of {counted} non-saturated datasets, worse on {lost}, tied on {counted - won - lost}.")
    chosen = [tally.get((suite, learner), [0, 0, 0]) for suite, learner in CURRENT.items()]
    won, counted = sum(t[0] for t in chosen), sum(t[1] for t in chosen)
    overall = "reproduced" if counted and won > counted / 2 else "not reproduced"
    lines += ["", f"At the package defaults (reward_agg on Hidden-Unc, qval_agg with pairwise labels on Hidden-Con, "
                  f"the protocols the ladder chose on validation worlds) the learner is better "
                  f"on {won} of {counted} non-saturated datasets: **{overall}** (the paper: the learnt policies "
                  "outperform all heuristics on most datasets)."]
    lines += ["", *aggregate_headline(current)]
    return lines


def aggregate_headline(current: dict, n_boot: int = 2000, seed: int = 2017) -> list[str]:
    """The headline as an aggregate: the probability that the learner (at the current
    defaults) beats the best heuristic on a test world, per non-saturated spectrum dataset,
    averaged over those datasets, with a stratified bootstrap interval (worlds resampled
    within datasets, one draw for both policies). `current`: {dataset: (data, learner)}."""
    import numpy as np

    from harness.reporting.aggregate import improvements

    matrices, names = [], []
    for dataset, (data, learner) in sorted(current.items()):
        heuristic = best(data, HEURISTICS)
        room = headroom(data)
        if learner not in data or heuristic is None or room is None or room["mean"] < 0.10:
            continue
        worlds = sorted(set(data[learner]) & set(data[heuristic]))
        # per policy its (replicates, worlds) runs: the aggregate resamples a learner's replicates too
        matrices.append([np.array([[run[sorted(data[p]).index(w)] for w in worlds] for run in data[p].runs])
                         for p in (learner, heuristic)])
        names.append(dataset)
    if not matrices:
        return ["No non-saturated spectrum dataset is stored: no aggregate verdict."]
    record = next(r for r in improvements(matrices, ["learner", "heuristic"], 0.95, n_boot, seed)
                  if r["a"] == "learner")
    verdict = ("better" if record["ci_lo"] > 0.5 else "worse" if record["ci_hi"] < 0.5 else "no better or worse")
    return [f"As an aggregate (the probability of improvement, averaged over the {len(names)} non-saturated "
            f"datasets, 95% stratified bootstrap interval, {n_boot} draws): P(learner > best heuristic) = "
            f"{record['probability']:.2f} [{record['ci_lo']:.2f}, {record['ci_hi']:.2f}] on a test world: the "
            f"learner is {verdict} than the best heuristic across the spectrum (0.5: as likely to win as to "
            "lose; the best heuristic is chosen per dataset as in the table: on validation worlds where every "
            "heuristic was tuned there, else on the test worlds, the strictest opponent for the learner; a learner of several replicates counts every replicate against it)."]


def gap_rows(reports: Path) -> list[str]:
    """Per dataset of every paper suite where the hallucinating oracle ran: the clairvoyant
    oracle's lead over the best learner split into information and features, as the report's
    gap table computes it (the suite file gives each label's policy id)."""
    from harness.reporting.compare import comparisons
    from harness.reporting.gaps import gaps
    from harness.reporting.scores import read_scores
    from harness.reporting.styles import policy_styles
    from harness.spec.suite import load_suite

    lines = ["| suite / dataset | clairvoyant - hallucinating | hallucinating - best learner | best learner | "
             "information share | reading |", "|---|---|---|---|---|---|"]
    for path in sorted((ROOT / "suites" / "paper").glob("*.yaml")):
        resolved = load_suite(path)
        scores_csv = report_dir(reports, resolved.suite.name) / "scores.csv"
        if "oracle_hallucinating" not in {p.id for p in resolved.policies} or not scores_csv.exists():
            continue
        styles = policy_styles([(p.label, p.id) for p in resolved.policies])
        records = comparisons(read_scores(scores_csv), [d.name for d in resolved.datasets], styles, strict=False)
        rooms = {r["dataset"]: r for r in records if r["what"] == "headroom" and r["n"]}
        for g in gaps(records):
            info, feat = g["information"], g["features"]
            share = g["information_share"]
            said = reading(info, feat)
            if g["dataset"] in rooms and rooms[g["dataset"]]["mean"] < 0.10:
                said = f"saturated (headroom {rooms[g['dataset']]['mean']:.3f}): {said}"
            lines.append(f"| {resolved.suite.name} / {g['dataset']} | {cell(info)} | {cell(feat)} | {feat['b']} | "
                         f"{'-' if share != share else f'{share:.0%}'} | {said} |")
    return lines if len(lines) > 2 else ["No paper suite's report holds the hallucinating oracle."]


def reading(info: dict, feat: dict) -> str:
    """What a gap row says, from the two CIs alone."""
    if feat["ci_lo"] > 0:
        return "a learner with better features can still gain (the feature gap excludes 0)"
    if feat["ci_hi"] < 0:
        return "the reference is below the learner, so it splits nothing (see the gap note)"
    if info["ci_lo"] > 0:
        return "the learner is level with the reference (CI holds 0): the lead is information the robot lacks"
    return "no gap to split (the oracle's lead is within noise)"


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--reports", default=str(ROOT / "docs" / "results" / "paper"))
    parser.add_argument("--out", default=str(ROOT / "docs" / "results" / "paper" / "CLAIMS.md"))
    args = parser.parse_args()
    reports = Path(args.reports)
    text = [HEADER, "", *claim_rows(reports), "", "## Learners against the best heuristic on the spectrum", "",
            *spectrum_rows(reports), "", "## Where the oracle's lead over the learner comes from", "", GAP_TEXT, "",
            *gap_rows(reports), "", "## Notes", ""]
    text += [f"- **{claim_id}**: {note}" for claim_id, note in NOTES.items()]
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text("\n".join(text) + "\n")
    print(f"wrote {args.out}")


HEADER = """# Claims of the paper, checked

Generated by `scripts/claims.py` from the reports of the suites in `suites/paper/` (beside
this file; each report's `scores.csv` holds every test episode's score). Each row: a paired difference of final reward over the same test
worlds (paired by world id, 95% Student-t CI; where a learner has replicates, models
trained with several seeds, the two-level bootstrap over replicates and worlds, with how
many replicates alone are better or worse); verdict *reproduced* when the CI excludes 0
in the claimed direction, *not reproduced (reversed)* when it excludes 0 the other way,
*inconclusive* otherwise, and also where the CI excludes 0 but no more than half of the
replicates alone say so (the verdict would rest on some retrains only); a dataset whose headroom (best oracle minus `random`) is below
0.10 is *saturated* and gets no verdict. "best_heuristic" (and "best_other", the best
other policy that sees no world): chosen on the train split where every candidate has a
validation score there (a tuned heuristic's, of its chosen lambda, and a learner's, of its
kept iteration, on the validation worlds of the train split, the mean over its replicates:
"(validation)"), else the one of best mean on the test worlds ("(test mean)": chosen on
the worlds it is compared on, which favours it, so a claim against it is the strictest
one). The last column repeats a heuristic-only comparison with Isler et al.'s
metric semantics (`belief: {semantics: rpg_ig}`)."""


GAP_TEXT = """Where the hallucinating oracle (a belief-only reference: it keeps a posterior over a bank
of train worlds and acts on its expectation, docs/policies.md) ran, the clairvoyant oracle's
lead over the best learner splits in two, each paired by test world (mean [95% CI]): the
information the robot does not have (clairvoyant - hallucinating) and what the learner's
features do not express (hallucinating - best learner). The share is the information part
of the sum, given only where both parts are positive."""


if __name__ == "__main__":
    main()
