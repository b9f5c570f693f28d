"""The harness side of learning: the train split a learner may see (and nothing else),
training each learner once per (dataset, configuration), and the model store."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import joblib

from .config import stable_hash
from .errors import FairnessError

LEARNER_VERSION = 1


@dataclass(frozen=True)
class WorldRef:
    """A cached instance by reference, for roll-ins run on other workers."""

    dataset: object
    seed: int
    key: str
    cache_dir: str

    def load(self):
        from .tasks import cached_instance

        return cached_instance(self.dataset, self.seed, self.key, Path(self.cache_dir))


@dataclass(frozen=True)
class TrainSplit:
    """The instances of a dataset's train split. Built only by the runner, which passes the
    keys of the dataset's test worlds: any overlap is refused, so no training code can be
    handed a test world. `refs` (same order) let roll-ins load the worlds on other workers;
    `map` runs a task function over argument tuples there, returning results in order."""

    instances: tuple
    test_keys: frozenset = field(repr=False)
    refs: tuple | None = field(default=None, repr=False)
    map: object = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        leaked = [i.key for i in self.instances if i.key in self.test_keys]
        if self.refs is not None:
            leaked += [r.key for r in self.refs if r.key in self.test_keys]
        if leaked:
            raise FairnessError(f"test instances {leaked} were about to reach training code")
        if not self.instances:
            raise FairnessError("a learner needs at least one train world (set the dataset's 'train')")

    def handle(self, index: int):
        """What a roll-in task gets for world `index`: a reference when tasks run elsewhere."""
        return self.refs[index] if (self.refs is not None and self.map is not None) else self.instances[index]

    def run(self, fn, arg_tuples: list) -> list:
        """`fn(*args)` for each tuple, in order, on the executor when there is one."""
        if self.map is None:
            return [fn(*args) for args in arg_tuples]
        return self.map(fn, arg_tuples)

    def __len__(self) -> int:
        return len(self.instances)

    def __iter__(self):
        return iter(self.instances)

    def __getitem__(self, index):
        return self.instances[index]


def is_learner(policy_cls) -> bool:
    return bool(getattr(policy_cls, "is_learner", False))


def model_key(dataset, train_keys: list[str], policy_spec, belief_spec, seed: int) -> str:
    return stable_hash({"dataset": dataset.instance_spec(), "problem": dataset.problem.model_dump(mode="json"),
                        "train": sorted(train_keys), "policy": policy_spec.model_dump(mode="json"),
                        "belief": belief_spec.model_dump(mode="json") if belief_spec else None,
                        "seed": seed, "version": LEARNER_VERSION})


def save_model(learner, path: Path) -> None:
    """Store the fitted policy and its training history, atomically."""
    import os
    import tempfile

    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    os.close(fd)
    try:
        joblib.dump(learner.policy_, tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    from .report import atomic_write

    atomic_write(path.with_suffix(".json"), json.dumps({"history": learner.history_,
                                                        "best_iteration": learner.best_iteration_},
                                                       indent=1, default=float) + "\n")
