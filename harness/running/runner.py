"""Running the planned units: render the worlds that are missing, train the learners that
are untrained, run the episodes (each finished one stored at once). `harness.pipeline`
strings these steps together with planning and reporting."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from ..config import ResolvedSuite
from .planning import InstanceSlot, Unit, needs_model, trainings, worlds, worlds_to_render
from .store import Store
from .isolation import close_policy_processes, containment
from .tasks import TaskFailure, episode_task, render_task
from .training import train


@dataclass
class RunOutcome:
    planned: int = 0
    skipped: int = 0
    stored: int = 0
    rendered: int = 0
    failures: list = field(default_factory=list)
    records: list = field(default_factory=list)
    seconds: dict = field(default_factory=dict)  # wall time per stage: rendering, training, episodes
    training_seconds: dict = field(default_factory=dict)  # wall time per trained model ("policy@dataset")


def slot_unit_id(slot: InstanceSlot) -> str:
    return f"world {slot.dataset}/{slot.split}/{slot.index} (seed {slot.seed})"


def render(missing: list[InstanceSlot], resolved: ResolvedSuite, executor, cache_dir: Path, progress=None):
    """Render missing instances into the cache; returns {instance key: failure}."""
    failures = {}
    args = [(w.key, resolved.datasets[w.dataset_index], w.seed, str(cache_dir)) for w in missing]
    names = {w.key: slot_unit_id(w) for w in missing}
    for result in executor.run(render_task, args):
        if isinstance(result, TaskFailure):
            failures[result.unit] = TaskFailure(names[result.unit], result.error, result.detail)
        if progress:
            progress()
    return failures


def execute(units: list[Unit], resolved: ResolvedSuite, executor, store: Store, cache_dir: Path,
            progress=None, broken_worlds=frozenset(), models: dict | None = None):
    """Run the units, storing each finished episode at once; returns the failures.
    `models` maps (dataset index, policy index) to a trained model's path."""
    failures = []
    models = models or {}
    belief = resolved.suite.belief
    runnable = [u for u in units if u.instance_key not in broken_worlds
                and ((u.dataset_index, u.policy_index) in models or not needs_model(resolved, u))]
    how = containment(resolved)
    args = [(u, resolved.datasets[u.dataset_index], resolved.policies[u.policy_index], str(cache_dir), belief,
             models.get((u.dataset_index, u.policy_index)), how)
            for u in sorted(runnable, key=lambda u: (u.instance_key, u.policy_index))]
    for result in executor.run(episode_task, args):
        if isinstance(result, TaskFailure):
            failures.append(result)
        else:
            store.put(result)
        if progress:
            progress()
    return failures


def run_units(todo: list[Unit], resolved: ResolvedSuite, executor, store: Store, out_dir: Path, cache_dir: Path,
              outcome: RunOutcome, console=None) -> None:
    """Render what is missing, train what is untrained, run the episodes (each stored)."""
    from .progress import progress_bar

    say = console.print if console is not None else (lambda message: None)
    stored_before = store.count()
    clock = time.perf_counter()
    with progress_bar(console) as bar:
        missing = worlds_to_render(todo, resolved, out_dir, cache_dir)
        broken = {}
        if missing:
            broken = render(missing, resolved, executor, cache_dir, bar.task("rendering worlds", len(missing)))
            outcome.rendered = len(missing) - len(broken)
            outcome.failures += list(broken.values())
        outcome.seconds["rendering"], clock = time.perf_counter() - clock, time.perf_counter()
        test_keys = {w.key for w in worlds(resolved, "test")}
        models, train_failures = train(todo, resolved, trainings(resolved), test_keys, out_dir, cache_dir, say,
                                       executor, outcome.training_seconds)
        outcome.failures += train_failures
        outcome.seconds["training"], clock = time.perf_counter() - clock, time.perf_counter()
        try:
            outcome.failures += execute(todo, resolved, executor, store, cache_dir, bar.task("episodes", len(todo)),
                                        frozenset(broken), models)
        finally:
            close_policy_processes()  # those an in-process executor started
        outcome.seconds["episodes"] = time.perf_counter() - clock
    outcome.stored = store.count() - stored_before
