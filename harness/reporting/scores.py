"""The one score matrix every report part reads: per dataset, policies x test world ids,
built once from the store's rows. Tables, comparisons, figures and the page take their
numbers from it, and pair policies by world id everywhere (a policy that misses a world
is missing there, never shifted onto another world)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .stats import score


@dataclass
class ScoreMatrix:
    """Test-split scores by (dataset, policy) and world id: the final reward, the coverage
    AUC and the cumulative-reward curve of each stored episode."""

    final: dict = field(default_factory=dict)    # (dataset, policy) -> {world id: final reward}
    auc: dict = field(default_factory=dict)      # (dataset, policy) -> {world id: coverage AUC}
    curves: dict = field(default_factory=dict)   # (dataset, policy) -> {world id: (T + 1,) curve}

    def values(self, dataset: str, policy: str, measure: str = "final") -> dict:
        """{world id: score} of `policy` on `dataset` under `measure` ("final" or "auc")."""
        return (self.auc if measure == "auc" else self.final).get((dataset, policy), {})

    def by_policy(self, dataset: str, measure: str = "final") -> dict:
        """{policy: {world id: score}} of every policy stored on `dataset`."""
        table = self.auc if measure == "auc" else self.final
        return {p: v for (d, p), v in table.items() if d == dataset}

    def worlds(self, dataset: str) -> list[int]:
        """Every test world id stored on `dataset` for any policy, sorted."""
        return sorted({w for (d, _), v in self.final.items() if d == dataset for w in v})

    def column(self, dataset: str, policy: str, measure: str = "final", worlds=None) -> np.ndarray:
        """The policy's scores aligned to `worlds` (default: the dataset's), NaN where missing."""
        worlds = self.worlds(dataset) if worlds is None else worlds
        mine = self.values(dataset, policy, measure)
        return np.array([mine.get(w, np.nan) for w in worlds], float)

    def subset(self, dataset: str) -> "ScoreMatrix":
        """The matrix of `dataset` alone (what its figures read, sent to a worker)."""
        part = lambda table: {k: v for k, v in table.items() if k[0] == dataset}  # noqa: E731
        return ScoreMatrix(part(self.final), part(self.auc), part(self.curves))

    def curve_list(self, dataset: str, policy: str) -> list:
        """The policy's curves on `dataset`, in world id order."""
        mine = self.curves.get((dataset, policy), {})
        return [mine[w] for w in sorted(mine)]


def score_matrix(rows) -> ScoreMatrix:
    """The score matrix of the test-split `rows` (a `ScoreMatrix` is returned as it is)."""
    if isinstance(rows, ScoreMatrix):
        return rows
    out = ScoreMatrix()
    for r in rows:
        if r["split"] != "test":
            continue
        key, world = (r["dataset"], r["policy"]), r["world_index"]
        out.final.setdefault(key, {})[world] = score(r, "final")
        out.auc.setdefault(key, {})[world] = score(r, "auc")
        if "cumulative" in r:
            out.curves.setdefault(key, {})[world] = np.asarray(r["cumulative"], float)
    return out


SCORES_HEADER = "dataset,policy,world_index,final_reward,coverage_auc"


def scores_csv(matrix: ScoreMatrix) -> str:
    """`scores.csv`: every test episode's scores, a row per (dataset, policy, world id), in
    full precision, so any paired comparison of the report can be recomputed without the
    store (`read_scores`)."""
    lines = [SCORES_HEADER]
    for (dataset, policy), finals in sorted(matrix.final.items()):
        aucs = matrix.auc.get((dataset, policy), {})
        for world in sorted(finals):
            lines.append(f"{dataset},{policy},{world},{float(finals[world])!r},{float(aucs[world])!r}")
    return "\n".join(lines) + "\n"


def read_scores(path) -> ScoreMatrix:
    """The score matrix (final reward and coverage AUC, no curves) of a report's `scores.csv`."""
    from pathlib import Path

    text = Path(path).read_text().splitlines()
    if not text or text[0] != SCORES_HEADER:
        raise ValueError(f"{path}: not a scores.csv (first line {text[0] if text else ''!r}, "
                         f"expected {SCORES_HEADER!r})")
    out = ScoreMatrix()
    for number, line in enumerate(text[1:], start=2):
        try:
            dataset, policy, world, final, auc = line.split(",")
            key, world = (dataset, policy), int(world)
            out.final.setdefault(key, {})[world] = float(final)
            out.auc.setdefault(key, {})[world] = float(auc)
        except ValueError:
            raise ValueError(f"{path}:{number}: not a row of {SCORES_HEADER!r}: {line[:80]!r}") from None
    return out
