"""Running a plan: skip the stored episodes, render the worlds that are missing from the
cache, train the learners that are untrained, run the episodes (each finished one stored
at once). `harness.pipeline` strings these steps together with planning and reporting."""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from .planning import PlannedWorld, Unit, needs_model
from .context import RunContext
from .store import Store
from .isolation import close_policy_processes, containment
from .executors import instance_where, model_where, ships
from .tasks import TaskFailure, episode_task, render_task
from .transport import Packed, unpack
from .training import model_path, stored_model_ok, train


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


def skip_done(units, store: Store) -> list[Unit]:
    """The units whose episode is not in the store yet."""
    done = store.done_ids()
    return [u for u in units if u.unit_id not in done]


def _cached(cache_dir: Path, key: str) -> bool:
    return (Path(cache_dir) / key / "meta.json").exists()


def missing_worlds(units: list[Unit], cache_dir: Path) -> list[PlannedWorld]:
    """Distinct worlds the units need whose instance is not in the cache yet."""
    seen, out = set(), []
    for u in units:
        if u.instance_key in seen:
            continue
        seen.add(u.instance_key)
        if not _cached(cache_dir, u.instance_key):
            out.append(PlannedWorld(u.dataset_index, u.dataset, u.split, u.world_index, u.world_seed,
                                    u.instance_key))
    return out


def worlds_to_render(todo: list[Unit], run: RunContext) -> list[PlannedWorld]:
    """Test worlds the units need, plus the train worlds of learners still to train, that
    are not in the run's cache yet."""
    missing = missing_worlds(todo, run.cache_dir)
    needed = {u.slot for u in todo}
    for key, training in run.plan.trainings.items():
        if key in needed and not stored_model_ok(model_path(run.out_dir, training.key), quiet=True):
            missing += [w for w in training.train_worlds if w not in missing and not _cached(run.cache_dir, w.key)]
    return missing


def slot_unit_id(slot: PlannedWorld) -> str:
    return f"world {slot.dataset}/{slot.split}/{slot.index} (seed {slot.seed})"


def render(missing: list[PlannedWorld], run: RunContext, progress=None):
    """Render missing instances into the run's cache; returns {instance key: failure}."""
    failures = {}
    where = None if ships(run.executor) else str(run.cache_dir)  # None: rendered on the worker, sent back
    args = [(w.key, run.resolved.dataset_of(w), w.seed, where) for w in missing]
    names = {w.key: slot_unit_id(w) for w in missing}
    for result in run.executor.run(render_task, args):
        if isinstance(result, TaskFailure):
            failures[result.unit] = TaskFailure(names[result.unit], result.error, result.detail)
        elif isinstance(result, Packed):
            unpack(result, run.cache_dir)  # checked against its hash first
        if progress:
            progress()
    return failures


def execute(units: list[Unit], run: RunContext, progress=None, broken_worlds=frozenset(),
            models: dict | None = None):
    """Run the units on the run's executor, storing each finished episode at once in its
    store; returns the failures. `models` maps a unit's `slot` (dataset index, policy
    index, replicate) to its trained model's path."""
    failures = []
    models = models or {}
    resolved, executor, cache_dir = run.resolved, run.executor, run.cache_dir
    belief = resolved.suite.belief
    runnable = [u for u in units if u.instance_key not in broken_worlds
                and (u.slot in models or not needs_model(resolved, u))]
    how = containment(resolved)
    args = [(u, resolved.dataset_of(u), resolved.policy_of(u),
             instance_where(executor, cache_dir, u.instance_key), belief, model_where(executor, models.get(u.slot)),
             how)
            for u in sorted(runnable, key=lambda u: (u.instance_key, u.policy_index))]
    for result in executor.run(episode_task, args):
        if isinstance(result, TaskFailure):
            failures.append(result)
        else:
            run.store.put(result)
        if progress:
            progress()
    return failures


def _in_background(fn, *args):
    """Start `fn(*args)` in a daemon thread; returns a function that waits for it and
    returns its result or raises its exception (a daemon: a Ctrl-C in the main thread is
    not held up by a forest being fitted)."""
    box = {}

    def target():
        try:
            box["result"] = fn(*args)
        except BaseException as exc:  # noqa: BLE001: handed to the waiting thread
            box["error"] = exc

    thread = threading.Thread(target=target, name="training", daemon=True)
    thread.start()

    def result():
        thread.join()
        if "error" in box:
            raise box["error"]
        return box["result"]

    return result


def run_units(todo: list[Unit], run: RunContext, outcome: RunOutcome) -> None:
    """Render what is missing, train what is untrained, run the episodes `todo` of `plan`
    (each stored). On an executor of several workers, the episodes that need no trained
    model run while the learners train (their roll-ins and those episodes share the
    workers; the main process fits the forests meanwhile): the stages' seconds are then
    rendering, training (with those episodes alongside) and the episodes left after it."""
    from .progress import progress_bar

    resolved, executor, plan = run.resolved, run.executor, run.plan
    stored_before = run.store.count()
    clock = time.perf_counter()
    with progress_bar(run.console) as bar:
        missing = worlds_to_render(todo, run)
        broken = {}
        if missing:
            broken = render(missing, run, bar.task("rendering worlds", len(missing)))
            outcome.rendered = len(missing) - len(broken)
            outcome.failures += list(broken.values())
        outcome.seconds["rendering"], clock = time.perf_counter() - clock, time.perf_counter()
        needed = {u.slot for u in todo}
        if resolved.suite.sealed:  # in a sandbox that holds no test world, no key and no test seed
            from .contained_training import train_contained

            trainer, training = train_contained, (needed, resolved, plan.trainings, run.out_dir, run.cache_dir,
                                                  run.say, executor.workers, outcome.training_seconds)
        advance = bar.task("episodes", len(todo))
        needing = {u.unit_id for u in todo if needs_model(resolved, u)}
        untrained = [u for u in todo if u.unit_id not in needing]
        alongside = executor.pooled and untrained and needing
        # models training side by side leave a worker to the episodes alongside until they are done
        slots = threading.Semaphore(max(1, executor.workers - 1) if alongside else executor.workers)
        if not resolved.suite.sealed:
            trainer, training = train, (needed, run, plan.trainings, plan.test_keys, outcome.training_seconds, slots)
        try:
            if alongside:  # the main thread stores the episodes; the training thread only trains
                trained = _in_background(trainer, *training)
                outcome.failures += execute(untrained, run, advance, frozenset(broken))
                slots.release()  # those episodes are done: their worker trains too
                models, train_failures = trained()
                todo = [u for u in todo if u.unit_id in needing]
            else:
                models, train_failures = trainer(*training)
            outcome.failures += train_failures
            outcome.seconds["training"], clock = time.perf_counter() - clock, time.perf_counter()
            outcome.failures += execute(todo, run, advance, frozenset(broken), models)
        finally:
            close_policy_processes()  # those an in-process executor started
        outcome.seconds["episodes"] = time.perf_counter() - clock
    outcome.stored = run.store.count() - stored_before
