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
class TrainSplit:
    """The instances of a dataset's train split. Built only by the runner, which passes the
    keys of the dataset's test worlds: any overlap is refused, so no training code can be
    handed a test world."""

    instances: tuple
    test_keys: frozenset = field(repr=False)

    def __post_init__(self):
        leaked = [i.key for i in self.instances if i.key in self.test_keys]
        if leaked:
            raise FairnessError(f"test instances {leaked} were about to reach training code")
        if not self.instances:
            raise FairnessError("a learner needs at least one train world (set the dataset's 'train')")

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
