"""The comparison tables: one record per (dataset, policy) over the test worlds, written
as `table.csv`, `table.md` and `table.tex` (rows datasets, columns policies, cells the CI
of the final cumulative reward, best median in bold)."""

from __future__ import annotations

import numpy as np

from ..seeding import derive_seed
from .stats import bootstrap_indices, summarize


def summary_table(rows: list[dict], datasets: list[str], policies: list[str], confidence: float = 0.95,
                  method: str = "t", seed: int = 0) -> list[dict]:
    """One record per (dataset, policy) over the test-split rows; intervals are clipped to
    [0, 1], the range of the cumulative reward. The bootstrap is
    stratified by dataset and paired across policies: within a dataset, every policy's
    scores (ordered by test world) are resampled with the same world indices, drawn
    from a generator seeded by the root seed and the dataset name."""
    out = []
    for dataset in datasets:
        by_policy = {}
        for policy in policies:
            mine = sorted((r["world_index"], r["final_reward"]) for r in rows
                          if r["dataset"] == dataset and r["policy"] == policy and r["split"] == "test")
            if mine:
                by_policy[policy] = np.array([score for _, score in mine])
        if not by_policy:
            continue
        n_worlds = max(len(v) for v in by_policy.values())
        dataset_seed = derive_seed(seed, "bootstrap", dataset)
        indices = bootstrap_indices(n_worlds, seed=dataset_seed) if method == "bootstrap" else None
        for policy, scores in by_policy.items():
            record = summarize(scores, confidence, method, seed=derive_seed(dataset_seed, policy), indices=indices)
            # the cumulative reward lies in [0, 1]: so does its interval
            record["ci_lo"], record["ci_hi"] = max(record["ci_lo"], 0.0), min(record["ci_hi"], 1.0)
            out.append({"dataset": dataset, "policy": policy, **record})
    return out


def _best(records, dataset):
    candidates = [r for r in records if r["dataset"] == dataset]
    return max(candidates, key=lambda r: r["median"])["policy"] if candidates else None


def table_csv(records) -> str:
    lines = ["dataset,policy,n,mean,median,ci_lo,ci_hi"]
    for r in records:
        lines.append(f"{r['dataset']},{r['policy']},{r['n']},{r['mean']:.6f},{r['median']:.6f},"
                     f"{r['ci_lo']:.6f},{r['ci_hi']:.6f}")
    return "\n".join(lines) + "\n"


INCOMPLETE_NOTE = " `(n/N)`: only n of the N planned test worlds are stored (run the suite again)."


def incomplete(records) -> list[dict]:
    """The records of cells with fewer episodes stored than planned."""
    return [r for r in records if r["n"] < r.get("planned", r["n"])]


def _rows_of_cells(records, datasets, policies, bold, missing):
    """(dataset, [cell text per policy]) per dataset: the CI `[lo, hi]`, the best median
    wrapped by `bold`, `missing` where a policy has no result."""
    lookup = {(r["dataset"], r["policy"]): r for r in records}
    for dataset in datasets:
        best = _best(records, dataset)
        texts = []
        for policy in policies:
            record = lookup.get((dataset, policy))
            if record is None:
                texts.append(missing)
                continue
            text = f"[{record['ci_lo']:.3f}, {record['ci_hi']:.3f}]"
            if record["n"] < record.get("planned", record["n"]):
                text += f" ({record['n']}/{record['planned']})"  # an incomplete cell says so
            texts.append(bold(text) if policy == best else text)
        yield dataset, texts


def table_md(records, datasets, policies, confidence) -> str:
    head = "| dataset | " + " | ".join(policies) + " |"
    rule = "|---|" + "---|" * len(policies)
    lines = [f"Final cumulative reward on the test worlds, {confidence:.0%} CI `[lo, hi]`; "
             "best median in bold." + (INCOMPLETE_NOTE if incomplete(records) else ""), "", head, rule]
    for dataset, texts in _rows_of_cells(records, datasets, policies, lambda t: f"**{t}**", "-"):
        lines.append(f"| {dataset} | " + " | ".join(texts) + " |")
    return "\n".join(lines) + "\n"


def _tex_escape(text: str) -> str:
    return text.replace("\\", r"\textbackslash{}").replace("_", r"\_").replace("&", r"\&").replace("%", r"\%")


def table_tex(records, datasets, policies, confidence) -> str:
    lines = [r"\begin{tabular}{l" + "c" * len(policies) + "}", r"\toprule",
             "Dataset & " + " & ".join(_tex_escape(p) for p in policies) + r" \\", r"\midrule"]
    for dataset, texts in _rows_of_cells(records, datasets, policies, lambda t: r"\textbf{" + t + "}", "--"):
        lines.append(_tex_escape(dataset) + " & " + " & ".join(texts) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}",
              f"% cells: {confidence:.0%} CI of the final cumulative reward on the test worlds; "
              "bold: best median"]
    return "\n".join(lines) + "\n"
