"""The one score matrix every report part reads: per dataset and policy, every measure of
`stats.MEASURES` by (replicate, test world id), and the cumulative-reward curves, built
once from the store's rows. Tables, comparisons, aggregates and figures take their
numbers from it, and pair policies by world id everywhere (a policy that misses a world
is missing there, never shifted onto another world)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .stats import MEASURES


@dataclass
class ScoreMatrix:
    """Test-split scores: (dataset, policy) -> {measure: {(replicate, world id): value}},
    and (dataset, policy) -> {(replicate, world id): (T + 1,) curve}."""

    scores: dict = field(default_factory=dict)
    curves: dict = field(default_factory=dict)
    travels: dict = field(default_factory=dict)  # (dataset, policy) -> {(replicate, world): metres after each step}
    measure: str = "final"  # whose per-step values the curves are (`MEASURES[measure].curve`)

    def add(self, dataset: str, policy: str, replicate: int, world: int, values: dict, curve=None,
            travelled=None) -> None:
        mine = self.scores.setdefault((dataset, policy), {})
        for measure, value in values.items():
            mine.setdefault(measure, {})[(replicate, world)] = float(value)
        if curve is not None:
            self.curves.setdefault((dataset, policy), {})[(replicate, world)] = np.asarray(curve, float)
        if travelled:
            self.travels.setdefault((dataset, policy), {})[(replicate, world)] = np.asarray(travelled, float)

    def _cell(self, dataset: str, policy: str, measure: str) -> dict:
        return self.scores.get((dataset, policy), {}).get(measure, {})

    def replicates(self, dataset: str, policy: str) -> list[int]:
        """The replicates of `policy` stored on `dataset`, sorted ([0] for an untrained one)."""
        return sorted({r for r, _ in self._cell(dataset, policy, "final")})

    def values(self, dataset: str, policy: str, measure: str = "final") -> dict:
        """{world id: score} of `policy` on `dataset` under `measure`: a trained policy's
        mean over the replicates that ran the world."""
        sums: dict = {}
        for (_, world), value in sorted(self._cell(dataset, policy, measure).items()):
            total, count = sums.get(world, (0.0, 0))
            sums[world] = (total + value, count + 1)
        return {w: (t if c == 1 else t / c) for w, (t, c) in sorted(sums.items())}

    def runs(self, dataset: str, policy: str, measure: str = "final", worlds=None) -> np.ndarray:
        """(n_replicates, len(worlds)) scores, replicates in order, NaN where missing
        (`worlds`: default the dataset's)."""
        worlds = self.worlds(dataset) if worlds is None else worlds
        mine = self._cell(dataset, policy, measure)
        replicates = self.replicates(dataset, policy)
        out = np.full((len(replicates), len(worlds)), np.nan)
        for i, r in enumerate(replicates):
            out[i] = [mine.get((r, w), np.nan) for w in worlds]
        return out

    def policies(self, dataset: str) -> list[str]:
        return sorted(p for d, p in self.scores if d == dataset)

    def by_policy(self, dataset: str, measure: str = "final") -> dict:
        """{policy: {world id: score}} of every policy stored on `dataset` (`values`)."""
        return {p: self.values(dataset, p, measure) for p in self.policies(dataset)}

    def worlds(self, dataset: str) -> list[int]:
        """Every test world id stored on `dataset` for any policy, sorted."""
        return sorted({w for (d, _), cell in self.scores.items() if d == dataset for _, w in cell.get("final", {})})

    def column(self, dataset: str, policy: str, measure: str = "final", worlds=None) -> np.ndarray:
        """The policy's scores (`values`) aligned to `worlds` (default: the dataset's), NaN where missing."""
        worlds = self.worlds(dataset) if worlds is None else worlds
        mine = self.values(dataset, policy, measure)
        return np.array([mine.get(w, np.nan) for w in worlds], float)

    def subset(self, dataset: str) -> "ScoreMatrix":
        """The matrix of `dataset` alone (what its figures read, sent to a worker)."""
        part = lambda table: {k: v for k, v in table.items() if k[0] == dataset}  # noqa: E731
        return ScoreMatrix(part(self.scores), part(self.curves), part(self.travels), self.measure)

    def curve_list(self, dataset: str, policy: str) -> list:
        """The policy's curves on `dataset` in world id order: per world, the mean curve
        over the replicates that ran it."""
        by_world: dict = {}
        for (_, world), curve in sorted(self.curves.get((dataset, policy), {}).items()):
            by_world.setdefault(world, []).append(curve)
        return [curves[0] if len(curves) == 1 else np.mean(curves, axis=0) for _, curves in sorted(by_world.items())]


def score_matrix(rows, measure: str = "final") -> ScoreMatrix:
    """The score matrix of the test-split `rows` (a `ScoreMatrix` is returned as it is),
    its curves those of `measure` (the cumulative reward for final and auc). A row read
    from a report's scores.csv (`reported_rows`) holds its measures' values as `scores`
    and no curve."""
    if isinstance(rows, ScoreMatrix):
        return rows
    out, curve = ScoreMatrix(measure=measure), MEASURES[measure].curve
    for r in rows:
        if r["split"] != "test":
            continue
        if "scores" in r:
            out.add(r["dataset"], r["policy"], int(r["replicate"]), r["world_index"], r["scores"])
            continue
        out.add(r["dataset"], r["policy"], int(r.get("replicate", 0)), r["world_index"],
                {name: m.of(r) for name, m in MEASURES.items()}, curve(r), r.get("travelled"))
    return out


def reported_rows(matrix: ScoreMatrix, ids: dict) -> list[dict]:
    """The test rows of a report's score matrix (`read_scores`), each with its measures'
    values as `scores` and its policy's id from `ids` (label -> id), as `score_matrix` and
    the aggregate section read them."""
    rows = []
    for (dataset, policy), cells in sorted(matrix.scores.items()):
        for replicate, world in sorted(cells.get("final", {})):
            rows.append({"dataset": dataset, "policy": policy, "replicate": replicate, "world_index": world,
                         "split": "test", "policy_spec": {"id": ids.get(policy, policy)},
                         "scores": {m: cells.get(m, {}).get((replicate, world), float("nan")) for m in MEASURES}})
    return rows


KEYS = ("dataset", "policy", "replicate", "world_index")
SCORES_HEADER = ",".join(KEYS + tuple(m.column for m in MEASURES.values()))
_OLD_KEYS = ("dataset", "policy", "world_index")  # before replicates: read as replicate 0


def _header_measures(header: str) -> tuple[bool, list[str]] | None:
    """(written before replicates, the measures its columns hold) of a scores.csv header, or
    None if it is not one. A file written before a measure existed lacks its column: that
    measure reads as NaN."""
    columns = header.split(",")
    by_column = {m.column: name for name, m in MEASURES.items()}
    for keys, old in ((KEYS, False), (_OLD_KEYS, True)):
        rest = columns[len(keys):]
        if tuple(columns[:len(keys)]) == keys and rest and all(c in by_column for c in rest) \
                and len(set(rest)) == len(rest) and rest[:2] == ["final_reward", "coverage_auc"]:
            return old, [by_column[c] for c in rest]
    return None


def scores_csv(matrix: ScoreMatrix) -> str:
    """`scores.csv`: every test episode's scores, a row per (dataset, policy, replicate,
    world id) with a column per measure, in full precision, so any statistic of the report
    can be recomputed without the store (`read_scores`)."""
    lines = [SCORES_HEADER]
    for (dataset, policy), cell in sorted(matrix.scores.items()):
        for replicate, world in sorted(cell.get("final", {})):
            values = ",".join(repr(float(cell[m][(replicate, world)])) for m in MEASURES)
            lines.append(f"{dataset},{policy},{replicate},{world},{values}")
    return "\n".join(lines) + "\n"


def read_scores(path) -> ScoreMatrix:
    """The score matrix (every measure, no curves) of a report's `scores.csv`."""
    from pathlib import Path

    text = Path(path).read_text().splitlines()
    layout = _header_measures(text[0]) if text else None
    if layout is None:
        raise ValueError(f"{path}: not a scores.csv (first line {text[0] if text else ''!r}, "
                         f"expected {SCORES_HEADER!r})")
    old, held = layout
    out = ScoreMatrix()
    for number, line in enumerate(text[1:], start=2):
        try:
            fields = line.split(",")
            if old:
                fields.insert(2, "0")
            dataset, policy, replicate, world, *values = fields
            if len(values) != len(held):
                raise ValueError
            read = dict(zip(held, map(float, values)))
            out.add(dataset, policy, int(replicate), int(world), {m: read.get(m, float("nan")) for m in MEASURES})
        except ValueError:
            raise ValueError(f"{path}:{number}: not a row of {text[0]!r}: {line[:80]!r}") from None
    return out
