"""The learner plug-in contract (public API), in scikit-learn's estimator style, and the
train split a learner may see (and nothing else).

A learner is a policy id whose class has `is_learner = True`. The harness builds it with
its validated parameters plus `random_state`, calls `fit(train, problem, belief_spec=...,
progress=...)` once per dataset and configuration, stores `policy_` (a `Policy` that sees
only observations) with `history_` and `best_iteration_`, and evaluates `policy_` on the
test split. `train` is a `TrainSplit`: it refuses test worlds in code."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import FairnessError


@dataclass(frozen=True)
class TrainSplit:
    """The instances of a dataset's train split. Built only by the runner, which passes the
    keys of the dataset's test worlds: any overlap is refused, so no training code can be
    handed a test world. `handles` (same order) let roll-ins load the worlds on other
    workers; `map` runs a task function over argument tuples there, returning results in
    order; `shares` (with `map`) turns a large argument into what its tasks carry instead
    (`share`); `dataset` is the `ResolvedDataset` the worlds were made from (world generator,
    parameters, sensor), for a learner that renders worlds of its own."""

    instances: tuple
    test_keys: frozenset = field(repr=False)
    handles: tuple | None = field(default=None, repr=False)
    map: object = field(default=None, repr=False, compare=False)
    dataset: object = field(default=None, repr=False, compare=False)
    shares: object = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        leaked = [i.key for i in self.instances if i.key in self.test_keys]
        if self.handles is not None:
            leaked += [h.key for h in self.handles if h.key in self.test_keys]
        if leaked:
            raise FairnessError(f"test instances {leaked} were about to reach training code")
        if not self.instances:
            raise FairnessError("a learner needs at least one train world (set the dataset's 'train')")

    def handle(self, index: int):
        """What a roll-in task gets for world `index`: a handle when tasks run elsewhere."""
        return self.handles[index] if (self.handles is not None and self.map is not None) else self.instances[index]

    def share(self, value):
        """What to put in the argument tuples of `run` in place of `value`, a large object
        that many of its tasks need (a trained policy): on an executor, a reference that each
        worker loads once and keeps, so a task function gets the object itself without it
        being sent with every task; in-process (or with no `shares`) the object."""
        return self.shares(value) if (self.map is not None and self.shares is not None) else value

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


class Learner:
    """Base class of learners. `__init__` only validates and stores parameters (`Params`, a
    pydantic model); `fit` returns `self` and sets the fitted attributes, which end in `_`:
    `policy_` (the trained policy), `history_` (a list of JSON-serialisable dicts, one per
    iteration) and `best_iteration_` (1-based, or None)."""

    is_learner = True
    Params = None
    # modules loading a trained policy imports (its regressor's): a fork server of policy
    # processes imports them once, so each forked process only unpickles its model
    model_imports: tuple[str, ...] = ()

    @classmethod
    def warm_models(cls) -> None:
        """Make this process ready to load and run this learner's trained policies: import
        `model_imports` and compile (or load) the kernels they call. The warm-up calls it
        for every registered learner (filling the kernel cache), a fork server for the
        learners a run names (so that its policy processes start with them loaded)."""
        import importlib

        for module in cls.model_imports:
            importlib.import_module(module)

    def __init__(self, **params):
        self.params = self.Params(**params) if self.Params is not None else None

    def fit(self, train: TrainSplit, problem, oracle=None, belief_spec=None, progress=None) -> "Learner":
        """Train on `train` for the problem spec `problem`; `progress(message)` reports."""
        raise NotImplementedError


def split_indices(n: int, fraction: float) -> tuple[list[int], list[int]]:
    """(fit part, validation part) as indices into a train split of `n` worlds: the last
    `fraction` validates (at least one world); with one world (or no validation fraction)
    both parts are every world."""
    if n == 1 or fraction == 0.0:
        return list(range(n)), list(range(n))
    n_val = min(n - 1, max(1, int(round(fraction * n))))
    return list(range(n - n_val)), list(range(n - n_val, n))


def is_learner(policy_cls) -> bool:
    return bool(getattr(policy_cls, "is_learner", False))
