"""Results as data: `load(folder)` reads a suite's results folder into tidy pandas
DataFrames, one row per episode (`episodes`) and one row per step (`steps`), with the
configuration columns a user filters by; `export` writes them as Parquet; `aggregate`
builds the across-datasets verdicts of several results folders at once.

    from harness.results import load
    r = load("results/quickstart")
    r.episodes.groupby(["dataset", "policy"]).final_reward.mean()
    r.steps.query("dataset == 'lines_2d'").groupby(["policy", "t"]).cumulative.mean().unstack(0).plot()
"""

from __future__ import annotations

import contextlib
import json
import os
from dataclasses import dataclass
from pathlib import Path

from .errors import ConfigError, StoreError

EPISODE_COLUMNS = ("suite", "dataset", "world", "dimension", "kind", "T", "budget", "nodes_in_graph", "policy",
                   "policy_id", "policy_params", "replicate", "split", "world_index", "world_seed", "episode_seed",
                   "final_reward", "auc", "surface", "visible_share", "fscore", "chamfer", "travel", "steps", "wall_time",
                   "unit_id")


@dataclass(frozen=True)
class Results:
    """A results folder's episodes (one row each), steps (one row per t = 0..T) and suite."""

    episodes: object  # pandas.DataFrame
    steps: object     # pandas.DataFrame
    resolved: object  # harness.spec.config.ResolvedSuite


@contextlib.contextmanager
def opened(folder):
    """(store, resolved suite) of a results folder (`results/<suite>`), the suite's plug-ins
    imported as its run imported them; the store is closed after the block."""
    from . import registry
    from .spec.config import ResolvedSuite
    from .containment.plugin_probe import load_plugins
    from .running.store import STORE_NAME, Store
    from .spec.suite import plugin_set

    folder = Path(folder).absolute()
    if not (folder / STORE_NAME).exists():
        raise StoreError(f"{folder}: no results store ({STORE_NAME}) here")
    store = Store(folder, None, create=False)
    try:
        text = store.get_meta("resolved_suite")
        if text is None:
            raise StoreError(f"{folder}: the store holds no suite configuration yet (run the suite first)")
        try:
            resolved = ResolvedSuite.model_validate(json.loads(text))
        except ValueError as exc:  # pydantic's ValidationError included: another version wrote it
            raise StoreError(f"{folder}: the stored suite configuration is not readable by this version "
                             f"({type(exc).__name__}); run the suite again to re-create the report") from None
        registry.add_plugin_dirs(json.loads(store.get_meta("plugin_dirs") or "[]"))  # where the suite found them
        load_plugins(plugin_set(resolved.suite))
        yield store, resolved
    finally:
        store.close()


def _stored(folder: Path):
    """(resolved suite, the planned units' rows, labelled by the suite entries that ran them)."""
    from .pipeline import labelled_rows
    from .running.planning import make_plan
    from .running.sealing import stored_seal

    with opened(folder) as (store, resolved):
        units = make_plan(resolved, stored_seal(store)).units
        rows = labelled_rows(store.rows({u.unit_id for u in units}), resolved, units, store.path)
    return resolved, rows


def load(folder) -> Results:
    """The tidy tables of a results folder (`results/<suite>`)."""
    import pandas as pd

    from .spec.measures import kept, score

    resolved, rows = _stored(Path(folder))
    datasets = {d.name: d for d in resolved.datasets}
    episodes, steps = [], []
    for r in rows:
        d = datasets[r["dataset"]]
        episodes.append({
            "suite": resolved.suite.name, "dataset": r["dataset"], "world": d.world, "dimension": d.dimension,
            "kind": r["problem"]["kind"], "T": r["problem"]["T"], "budget": r["problem"].get("budget"),
            "nodes_in_graph": d.pose_graph.node_count, "policy": r["policy"], "policy_id": r["policy_spec"]["id"],
            "policy_params": json.dumps(r["policy_spec"]["params"], sort_keys=True),
            "replicate": r.get("replicate", 0), "split": r["split"],
            "world_index": r["world_index"], "world_seed": r["world_seed"], "episode_seed": r["episode_seed"],
            "final_reward": r["final_reward"], "auc": score(r, "auc"), "surface": score(r, "surface"),
            **{name: kept(r, name) for name in ("visible_share", "fscore", "chamfer")},
            "travel": r["travel"],
            "steps": r["steps"], "wall_time": r["wall_time"], "unit_id": r["unit_id"]})
        for t, cumulative in enumerate(r["cumulative"]):
            steps.append({"suite": resolved.suite.name, "dataset": r["dataset"], "policy": r["policy"],
                          "replicate": r.get("replicate", 0), "world_index": r["world_index"], "t": t,
                          "node": r["nodes"][t] if t < len(r["nodes"]) else None,
                          "reward": r["rewards"][t - 1] if t else 0.0, "cumulative": cumulative,
                          "travel": _at(r, "travelled", t), "chamfer": _at(r, "chamfer_steps", t),
                          "fscore": _at(r, "fscore_steps", t)})
    return Results(pd.DataFrame(episodes, columns=list(EPISODE_COLUMNS)), pd.DataFrame(steps), resolved)


def _at(row: dict, column: str, t: int) -> float:
    """A per-step column's value at step t (NaN where the episode was stored without it)."""
    values = row.get(column) or ()
    return float(values[t]) if t < len(values) else float("nan")


def export(folder, out, force: bool = False) -> list[Path]:
    """Write the episodes to `out` (Parquet) and the steps beside it (`<stem>.steps.parquet`);
    existing files are replaced only with `force`."""
    from .files import atomic_path
    from .running.store import check_writable

    out = Path(out)
    if out.suffix != ".parquet":
        raise ConfigError("-o", "must name a .parquet file", str(out))
    paths = [out, out.with_name(out.stem + ".steps.parquet")]
    there = [str(p) for p in paths if p.exists()]
    if there and not force:
        raise ConfigError("-o", "exists already (--force replaces it)", there[0])
    check_writable(out.parent)
    tables = load(folder)
    try:
        for frame, path in zip((tables.episodes, tables.steps), paths):
            path.parent.mkdir(parents=True, exist_ok=True)
            with atomic_path(path) as tmp:
                frame.to_parquet(tmp, index=False)
    except OSError as exc:
        raise ConfigError("-o", f"cannot write it there ({exc.strerror or type(exc).__name__})", str(out)) from None
    return paths


def aggregate(folders, out, measure: str = "final", n_boot: int = 2000) -> dict:
    """The aggregate section over several results folders (each dataset a stratum, named
    `<suite>/<dataset>`; policies matched by name), written into the folder `out`."""
    from .files import atomic_write
    from .reporting.verdicts import aggregate_csv, aggregate_md, aggregate_tex, save_plots, verdicts
    from .seeding import derive_seed

    stored = [(Path(folder), *_aggregated(Path(folder))) for folder in folders]
    names = [suite for _, suite, _, _, _ in stored]
    if len(set(names)) < len(names):  # two runs of one suite (two seeds, say): told apart by folder
        names = _folder_names([folder for folder, *_ in stored])
    rows, strata, seeds = [], [], []
    for name, (folder, _, seed, datasets, mine) in zip(names, stored):
        seeds.append(seed)
        for dataset, kind in datasets:
            strata.append((f"{name}/{dataset}", dataset, kind))
        rows += [dict(r, stratum=f"{name}/{r['dataset']}") for r in mine]
    result = verdicts(rows, strata, 0.95, derive_seed(seeds[0] if seeds else 0, "aggregate", *map(str, seeds)),
                      measure, n_boot)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(out / "aggregate.csv", aggregate_csv(result))
    atomic_write(out / "aggregate.md", aggregate_md(result))
    atomic_write(out / "aggregate.tex", aggregate_tex(result))
    import matplotlib

    matplotlib.use("Agg")
    save_plots(result, out)
    return result


def _aggregated(folder: Path):
    """(suite name, root seed, [(dataset, problem kind)], test rows) of a results folder: its
    store's episodes, or, where it holds no store, a report's scores.csv and manifest.json
    (a committed report: `docs/results/...`)."""
    from .running.store import STORE_NAME

    if (folder / STORE_NAME).exists() or not (folder / "scores.csv").exists():
        resolved, rows = _stored(folder)
        return (resolved.suite.name, resolved.suite.seed,
                [(d.name, d.problem.kind) for d in resolved.datasets], rows)
    from .reporting.scores import read_scores, reported_rows

    try:
        config = json.loads((folder / "manifest.json").read_text())["config"]
        suite = config["suite"]
        datasets = [(d["name"], (d.get("problem") or suite["problem"])["kind"]) for d in config["datasets"]]
        ids = {p.get("name") or p["id"]: p["id"] for p in config["policies"]}
        matrix = read_scores(folder / "scores.csv")
    except (OSError, KeyError, TypeError, ValueError) as exc:
        raise StoreError(f"{folder}: neither a results store nor a readable report (scores.csv and "
                         f"manifest.json: {type(exc).__name__} {str(exc)[:120]})") from None
    return suite["name"], suite["seed"], datasets, reported_rows(matrix, ids)


def _folder_names(folders: list[Path]) -> list[str]:
    """Distinct names of results folders: their paths from the deepest folder they share."""
    resolved = [folder.resolve() for folder in folders]
    if len(set(resolved)) < len(resolved):
        raise ConfigError("aggregate", "a results folder is named twice", str(folders[0]))
    common = Path(os.path.commonpath(resolved))
    return [str(folder.relative_to(common)) if folder != common else folder.name for folder in resolved]
