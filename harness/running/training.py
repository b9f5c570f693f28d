"""Training learners: each once per (dataset, configuration), on that dataset's train
split only, its roll-ins on the executor's workers; the fitted policy is stored under a
hash of everything that produced it and reused on every rerun."""

from __future__ import annotations

import json
import sys
import threading
import time
import traceback
import zlib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import joblib

from .. import registry
from ..errors import FairnessError
from ..files import atomic_path, atomic_write
from ..spec.candidates import TUNE_KEY, is_tuned
from ..contracts.learner import TrainSplit
from .isolation import containment
from .planning import LEARNER_VERSION, model_key  # noqa: F401 (public names here too)
from .tasks import TaskFailure, budgeted, cached_instance, one_line
from .executors import instance_where, is_pooled, ships
from .workers import apply_thread_budget
from .tuning import Tuner


@dataclass(frozen=True)
class InstanceHandle:
    """A cached instance by reference, for roll-ins run on other workers: `where` is the
    cache folder's path, or the instance's `transport.Shipment` where the workers do not
    see that folder."""

    dataset: object
    seed: int
    key: str
    where: object

    def load(self):
        return cached_instance(self.dataset, self.seed, self.key, self.where)


def model_path(out_dir: Path, key: str) -> Path:
    return Path(out_dir) / "models" / f"{key}.joblib"


def _file_checksum(path: Path) -> str:
    return f"{zlib.crc32(Path(path).read_bytes()):08x}"


def save_model(learner, path: Path) -> None:
    """Store the fitted policy and its training history (with the model file's checksum),
    atomically: the history last, so a model without one is never taken as complete."""
    with atomic_path(path) as tmp:
        joblib.dump(learner.policy_, tmp)
    atomic_write(path.with_suffix(".json"), json.dumps({"history": learner.history_,
                                                        "best_iteration": learner.best_iteration_,
                                                        "diagnostics": getattr(learner, "diagnostics_", {}),
                                                        "checksum": _file_checksum(path)},
                                                       indent=1, default=float) + "\n")


def stored_model_ok(path: Path, quiet: bool = False) -> bool:
    """Whether a stored model is complete and undamaged; a damaged one is reported in one
    line (it is trained again)."""
    if not path.exists():
        return False
    try:
        expected = json.loads(path.with_suffix(".json").read_text())["checksum"]
        if expected == _file_checksum(path):
            return True
        problem = "checksum mismatch"
    except Exception as exc:
        problem = f"{type(exc).__name__}: {str(exc)[:120]}"
    if not quiet:
        print(f"notice: {path}: damaged stored model ({problem}); training it again", file=sys.stderr)
    return False


def _executor_map(executor):
    """A `TrainSplit.map` running task functions on the executor's workers (in order),
    or None to run them in-process."""
    if not is_pooled(executor):
        return None

    def run_map(fn, arg_tuples):
        return list(executor.run(budgeted, [(fn, *args) for args in arg_tuples]))

    return run_map


def training_name(resolved, training) -> str:
    """"policy@dataset" of a model, "#k" after it for replicate k > 0 (the training records'
    and the progress lines' name)."""
    name = f"{resolved.policy_of(training).label}@{resolved.dataset_of(training).name}"
    return name + (f"#{training.replicate}" if training.replicate else "")


def train(needed: set, run, trainings: dict, test_keys: set, seconds: dict | None = None, slots=None):
    """Train every model of `trainings` that the slots `needed` ((dataset index, policy
    index, replicate)) name, into the run's results folder (a `RunContext`; stored
    models are reused). `test_keys` are the instance keys no learner may be handed.
    Returns ({slot: model path}, failures); `seconds` gets each model's wall time. With
    several models to train and several workers, each worker fits one model at a time,
    its roll-ins in that worker (replicates train side by side), at most as many at once
    as `slots` (a semaphore; default: one per worker) allows, so that episodes running
    alongside keep a worker; a single model fits here, its roll-ins on the workers."""
    resolved, executor, out_dir, cache_dir, say = run.resolved, run.executor, run.out_dir, run.cache_dir, run.say
    models, failures, todo = {}, [], []
    for slot, training in sorted(trainings.items()):
        if slot not in needed:
            continue
        path = model_path(out_dir, training.key)
        if stored_model_ok(path):
            models[slot] = str(path)
        else:
            todo.append((slot, training))
    if is_pooled(executor) and len(todo) > 1:
        say(f"training {len(todo)} models on {executor.workers} workers, one model per worker at a time")
        args = [(slot, training, resolved, frozenset(test_keys), *_task_folders(executor, training, out_dir, cache_dir))
                for slot, training in sorted(todo, key=lambda item: -_expected_work(resolved, item[1]))]
        slots = slots if slots is not None else threading.Semaphore(executor.workers)

        def one(task_args):
            with slots:  # a worker's turn: released when this model is stored
                return list(executor.run(training_task, [task_args]))[0]

        with ThreadPoolExecutor(executor.workers, thread_name_prefix="training") as pool:
            results = list(pool.map(one, args))
        for slot, name, result, wall in results:
            if isinstance(result, TaskFailure):
                failures.append(result)
                continue
            if isinstance(result, list):  # fitted on a worker that does not see the results folder
                result = str(_store_sent(result, Path(out_dir) / "models"))
            models[slot] = result
            say(f"trained {name} ({wall:.0f} s)")
            if seconds is not None:
                seconds[name] = wall
        return models, failures
    for slot, training in todo:
        name, result, wall = fit_one(training, resolved, test_keys, Path(out_dir), str(cache_dir), say, executor)
        if isinstance(result, TaskFailure):
            failures.append(result)
            continue
        models[slot] = result
        if seconds is not None:
            seconds[name] = wall
    return models, failures


def _expected_work(resolved, training) -> float:
    """A rough size of a training, to start the longest first: train worlds times the
    learner's iterations."""
    params = resolved.policy_of(training).params
    return len(training.train_worlds) * float(params.get("iterations", 1) or 1)


def _task_folders(executor, training, out_dir: Path, cache_dir: Path) -> tuple:
    """A training task's results folder and cache: their paths, or where the workers do not
    see them, no results folder (the task sends its model back) and its train worlds'
    shipments."""
    if not ships(executor):
        return str(out_dir), str(cache_dir)
    return None, {w.key: executor.send(Path(cache_dir) / w.key, "instances") for w in training.train_worlds}


def _store_sent(packed: list, folder: Path) -> Path:
    """Write a model sent back by a worker (its file, then its history: the history last,
    as `save_model` does) into `folder`, each checked against its hash; its path."""
    from .transport import unpack

    paths = [unpack(p, folder) for p in packed]
    return paths[0]


def training_task(slot, training, resolved, test_keys: frozenset, out_dir: str | None, cache):
    """One model fitted in a worker, its roll-ins there: (slot, name, model path or
    `TaskFailure`, seconds). With no `out_dir` (a worker that does not see the results
    folder), the model is fitted into this worker's own folder and returned packed (its
    file and its history, in that order)."""
    from .transport import pack, worker_root

    apply_thread_budget()
    folder = Path(out_dir) if out_dir is not None else worker_root() / "trained"
    name, result, wall = fit_one(training, resolved, test_keys, folder, cache, lambda message: None, None)
    if out_dir is None and not isinstance(result, TaskFailure):
        result = [pack(Path(result)), pack(Path(result).with_suffix(".json"))]
    return slot, name, result, wall


def fit_one(training, resolved, test_keys, out_dir: Path, cache, say, executor):
    """Fit and store one model: (name, its path or a `TaskFailure`, seconds). Its roll-ins
    run on `executor`'s workers where it has several, else here. `cache` is the cache
    folder, or (in a worker that does not see it) the train worlds' shipments by key."""
    dataset, spec = resolved.dataset_of(training), resolved.policy_of(training)
    name = training_name(resolved, training)
    path = model_path(out_dir, training.key)
    started = time.perf_counter()
    try:
        split = TrainSplit(tuple(cached_instance(dataset, w.seed, w.key, cache) for w in training.train_worlds),
                           frozenset(test_keys),
                           handles=tuple(InstanceHandle(dataset, w.seed, w.key, instance_where(executor, cache, w.key))
                                         for w in training.train_worlds),
                           map=_executor_map(executor), dataset=dataset, shares=executor.share if executor is not None else None)
        if is_tuned(spec):
            learner = Tuner(spec.id, spec.params[TUNE_KEY], random_state=training.seed,
                            containment=containment(resolved))
        else:
            learner = registry.resolve("policy", spec.id)(**{**spec.params, "random_state": training.seed})
        say(f"training {name} on {len(split)} train worlds")
        learner.fit(split, dataset.problem, belief_spec=resolved.suite.belief,
                    progress=lambda message: say(f"  {name}: {message}"))
        save_model(learner, path)
    except FairnessError:
        raise
    except Exception as exc:
        return name, TaskFailure(name, one_line(exc), traceback.format_exc()), 0.0
    return name, str(path), time.perf_counter() - started
