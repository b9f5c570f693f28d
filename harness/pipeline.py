"""The main job, `python -m harness run`: a short pipeline of named steps over the stages —
plan, skip what is stored, run the rest (render, train, execute; each episode stored at
once), report."""

from __future__ import annotations

import json
from pathlib import Path

from . import registry
from .spec.config import ResolvedSuite
from .errors import HarnessError, StoreError
from .reporting.manifest import record_run
from .reporting.report import write_report
from .running.executors import is_pooled, make_executor, ships
from .running.workers import check_workers
from .running.planning import make_plan
from .running.context import RunContext
from .running.runner import RunOutcome, run_units, skip_done
from .running.sealing import check_store_seal, open_seal
from .running.store import STORE_NAME, Store, check_writable, remove_store
from .spec.suite import plugin_set
from .warmup import warm_if_cold


def default_cache(results_root: Path) -> Path:
    return Path(results_root) / ".cache" / "instances"


def labelled_rows(rows: list[dict], resolved: ResolvedSuite, units, where: Path) -> list[dict]:
    """The stored `rows` of the planned `units`, each labelled by the unit it is the
    episode of: a unit id is a hash of what ran (policy id and parameters, world, problem,
    seeds, model), so the label and dataset name a row gets are those of the suite entry
    that ran it, whatever names the suite gave them when it was stored. A row whose own
    stored policy spec is not that entry's is refused: it would put one policy's numbers
    under another's name."""
    by_id = {u.unit_id: u for u in units}
    out = []
    for row in rows:
        unit = by_id[row["unit_id"]]
        spec = resolved.policy_of(unit)
        stored = row["policy_spec"]
        if stored.get("id") != spec.id or stored.get("params") != spec.model_dump(mode="json")["params"]:
            raise StoreError(f"{where}: stored episode {row['unit_id']} was run by policy {stored.get('id')!r} "
                             f"{stored.get('params')}, not by {spec.label!r} ({spec.id!r} {spec.params}); "
                             "the store is damaged: move it away and run again")
        out.append(dict(row, policy=unit.policy, dataset=unit.dataset, policy_spec=spec.model_dump(mode="json")))
    return out


def report(run: RunContext, force: bool = True, strict: bool = True) -> list[dict]:
    """Write the report of the run's planned units from its store into its results folder
    (with `force` off, only if what it is made from changed); returns the summary records.
    With `strict` off, a named comparison whose policies did not run on the same worlds is
    marked incomplete instead of refused (a run whose units failed still reports, then
    lists the failures). With an executor of more than one worker, each dataset's figures
    are drawn on its workers."""
    store, units = run.store, run.plan.units
    rows = labelled_rows(store.rows({u.unit_id for u in units}), run.resolved, units, store.path)
    # figures are drawn on the workers only where they see the cache (snapshots read instances)
    drawn_there = is_pooled(run.executor) and not ships(run.executor)
    return write_report(run, rows, force, strict, json.loads(store.get_meta("revisions") or "[]"),
                        run.executor.run if drawn_there else None, json.loads(store.get_meta("workers") or "{}"))


def _seal(resolved: ResolvedSuite, out_dir: Path, key_file):
    """A sealed run's seal (its key made in the results folder on the first run), checked
    against the store's, before anything starts; None for an unsealed run. Returns (seal,
    whether the key is new)."""
    recorded, episodes = None, False
    if (out_dir / STORE_NAME).exists():
        store = Store(out_dir, resolved.suite.name, create=False)
        try:
            recorded, episodes = store.get_meta("seal"), store.count() > 0
        finally:
            store.close()
    seal, made = open_seal(out_dir, key_file) if resolved.suite.sealed else (None, False)
    try:
        check_store_seal(json.loads(recorded) if recorded else None, seal, out_dir / STORE_NAME, episodes)
    except HarnessError:
        if made:
            Path(seal.path).unlink(missing_ok=True)
        raise
    return seal, made


def run(resolved: ResolvedSuite, results_root: Path, cache_dir: Path | None = None, workers: int | None = None,
        console=None, seal_key: str | None = None) -> RunOutcome:
    """Plan, skip what is stored, render / train / execute the rest, report. A sealed
    suite's key is `seal_key` (a file), else `<results>/<suite>/seal.key`."""
    # absolute: isolated policies run in another working directory and load models by path
    results_root = Path(results_root).absolute()
    out_dir = results_root / resolved.suite.name
    cache_dir = Path(cache_dir).absolute() if cache_dir else default_cache(results_root)
    check_writable(results_root)
    check_writable(cache_dir)
    # sealed runs are refused dask executors: nothing is written before an unreachable cluster is
    seal, made = _seal(resolved, out_dir, seal_key)
    made_key = Path(seal.path) if made else None
    # the executor first: an unreachable cluster is refused before anything is written
    with make_executor(resolved.suite.executor, workers, plugin_set(resolved.suite)) as executor:
        new_store = not (out_dir / STORE_NAME).exists()
        check_workers(resolved, executor)
        store = Store(out_dir, resolved.suite.name)
        try:
            if getattr(executor, "worker_records", None):
                store.set_meta("workers", json.dumps(executor.worker_records, sort_keys=True))
            if seal is not None:
                store.set_meta("seal", json.dumps(seal.record()))
            the_plan = make_plan(resolved, seal)
            todo = skip_done(the_plan.units, store)
            context = RunContext(resolved, out_dir, cache_dir, executor, store, the_plan, console)
            outcome = RunOutcome(planned=len(the_plan.units), skipped=len(the_plan.units) - len(todo))
            if todo:
                record_run(store)
                compiling = warm_if_cold(console.print if console is not None else lambda message: None,
                                         executor.kernel_threads)
                if compiling:
                    outcome.seconds["compiling"] = compiling
                run_units(todo, context, outcome)
            # `harness report` re-renders from the store alone: it keeps the configuration
            store.set_meta("resolved_suite", json.dumps(resolved.to_json(), sort_keys=True))
            store.set_meta("plugin_dirs", json.dumps(registry.plugin_dirs()))  # the suite's folder, for `report`
            outcome.records = report(context, force=False, strict=not outcome.failures)
        except HarnessError:
            if new_store and store.count() == 0:  # refused before any episode: leave nothing behind
                store.close()
                remove_store(out_dir)
                if made_key is not None:
                    made_key.unlink(missing_ok=True)
            raise
        finally:
            store.close()
    return outcome
