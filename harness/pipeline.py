"""The main job, `python -m harness run`: a short pipeline of named steps over the stages —
plan, skip what is stored, run the rest (render, train, execute; each episode stored at
once), report."""

from __future__ import annotations

import json
from pathlib import Path

from .config import ResolvedSuite
from .reporting.report import write_report
from .running.executors import make_executor
from .running.planning import plan, skip_done
from .running.runner import RunOutcome, run_units
from .running.store import Store, check_writable


def default_cache(results_root: Path) -> Path:
    return Path(results_root) / ".cache" / "instances"


def report(resolved: ResolvedSuite, units: list, store: Store, out_dir: Path, cache_dir: Path,
           force: bool = True) -> list[dict]:
    """Write the report of the planned `units` from the store (with `force` off, only if
    what it is made from changed); returns the summary records."""
    return write_report(out_dir, store.rows({u.unit_id for u in units}), resolved, units, cache_dir, force)


def run(resolved: ResolvedSuite, results_root: Path, cache_dir: Path | None = None, workers: int | None = None,
        console=None) -> RunOutcome:
    """Plan, skip what is stored, render / train / execute the rest, report."""
    results_root = Path(results_root)
    out_dir = results_root / resolved.suite.name
    cache_dir = Path(cache_dir) if cache_dir else default_cache(results_root)
    check_writable(results_root)
    check_writable(cache_dir)
    # the executor first: an unreachable cluster is refused before anything is written
    with make_executor(resolved.suite.executor, workers, resolved.suite.plugins) as executor:
        store = Store(out_dir, resolved.suite.name)
        try:
            units = plan(resolved)
            todo = skip_done(units, store)
            outcome = RunOutcome(planned=len(units), skipped=len(units) - len(todo))
            if todo:
                run_units(todo, resolved, executor, store, out_dir, cache_dir, outcome, console)
            # `harness report` re-renders from the store alone: it keeps the configuration
            store.set_meta("resolved_suite", json.dumps(resolved.to_json(), sort_keys=True))
            outcome.records = report(resolved, units, store, out_dir, cache_dir, force=False)
        finally:
            store.close()
    return outcome
