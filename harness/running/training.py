"""Training learners: each once per (dataset, configuration), on that dataset's train
split only, its roll-ins on the executor's workers; the fitted policy is stored under a
hash of everything that produced it and reused on every rerun."""

from __future__ import annotations

import json
import sys
import time
import traceback
import zlib
from dataclasses import dataclass
from pathlib import Path

import joblib

from .. import registry
from ..errors import FairnessError
from ..files import atomic_path, atomic_write
from ..candidates import TUNE_KEY, is_tuned
from ..learner import TrainSplit
from .isolation import containment
from .planning import LEARNER_VERSION, model_key  # noqa: F401 (public names here too)
from .tasks import TaskFailure, budgeted, cached_instance, one_line
from .tuning import Tuner


@dataclass(frozen=True)
class InstanceHandle:
    """A cached instance by reference, for roll-ins run on other workers."""

    dataset: object
    seed: int
    key: str
    cache_dir: str

    def load(self):
        return cached_instance(self.dataset, self.seed, self.key, Path(self.cache_dir))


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
    if executor is None or getattr(executor, "workers", 1) <= 1:
        return None

    def run_map(fn, arg_tuples):
        return list(executor.run(budgeted, [(fn, *args) for args in arg_tuples]))

    return run_map


def train(needed: set, resolved, trainings: dict, test_keys: set, out_dir: Path, cache_dir: Path, say=print,
          executor=None, seconds: dict | None = None):
    """Train every learner that the (dataset index, policy index) keys `needed` name
    (stored models are reused). Returns ({(dataset, policy): model path}, failures);
    `seconds` gets each model's wall time."""
    models, failures = {}, []
    for (d_index, p_index), training in sorted(trainings.items()):
        if (d_index, p_index) not in needed:
            continue
        path = model_path(out_dir, training.key)
        if stored_model_ok(path):
            models[(d_index, p_index)] = str(path)
            continue
        dataset, spec = resolved.datasets[training.dataset_index], resolved.policies[p_index]
        name = f"{spec.label}@{dataset.name}"
        try:
            split = TrainSplit(tuple(cached_instance(dataset, w.seed, w.key, cache_dir) for w in training.train_worlds),
                               frozenset(test_keys),
                               handles=tuple(InstanceHandle(dataset, w.seed, w.key, str(cache_dir))
                                             for w in training.train_worlds),
                               map=_executor_map(executor), dataset=dataset,
                               shares=getattr(executor, "share", None))
            if is_tuned(spec):
                learner = Tuner(spec.id, spec.params[TUNE_KEY], random_state=training.seed,
                                containment=containment(resolved))
            else:
                learner = registry.resolve("policy", spec.id)(**{**spec.params, "random_state": training.seed})
            say(f"training {name} on {len(split)} train worlds")
            started = time.perf_counter()
            learner.fit(split, dataset.problem, belief_spec=resolved.suite.belief,
                        progress=lambda message: say(f"  {name}: {message}"))
            save_model(learner, path)
            if seconds is not None:
                seconds[name] = time.perf_counter() - started
            models[(d_index, p_index)] = str(path)
        except FairnessError:
            raise
        except Exception as exc:
            failures.append(TaskFailure(name, one_line(exc), traceback.format_exc()))
    return models, failures
