"""The learner contract (`harness.Learner`), rule by rule: `__init__` takes the parameters
and `random_state` and fits nothing; `fit(train, problem, oracle=None, belief_spec=None,
progress=None)` on a small 2D train split returns `self` with a non-clairvoyant `policy_`
that pickles (the harness stores it), a JSON-serialisable `history_` of dicts with a
`validation` score (per iteration, or at the end) and a `best_iteration_` that is None or
points into it; the same `random_state` gives the same history and the same choices on a
world it never saw; `TrainSplit` refuses it a test world. `iterations` and `rollins`, when
the learner has them, are shrunk (`QUICK`) unless given."""

from __future__ import annotations

import inspect
from functools import cached_property

from ..sensing.instance import build_instance
from ..spec.suite import LOOSE_PARAMS, is_loose
from .rules import Broken, ContractError, Rule, problems_of, resolved_class, tiny_dataset

QUICK = {"iterations": 2, "rollins": 4}  # learner parameters the check shrinks, when the learner has them
FIT = "fit must be fit(self, train, problem, oracle=None, belief_spec=None, progress=None)"


class _Learner:
    """What the learner rules measure: two fits with the same `random_state`, built once."""

    def __init__(self, policy_id, params, seed, train_worlds):
        self.id, self.params, self.seed, self.train_worlds = policy_id, params, seed, train_worlds
        self.found: list[str] = []  # what fitting itself showed (fit's return, __init__'s attributes)

    @cached_property
    def cls(self):
        from ..contracts.learner import is_learner

        return resolved_class(self.id, is_learner, lambda cls: f"{self.id!r} is not a learner class "
                                                               "(is_learner = True, a harness.Learner)")

    @cached_property
    def signature(self) -> list[str]:
        fit = getattr(self.cls, "fit", None)
        names = list(inspect.signature(fit).parameters) if callable(fit) else []
        if names[1:3] != ["train", "problem"] or not {"oracle", "belief_spec", "progress"} <= set(names):
            raise Broken(f"{FIT} (got {names})")
        return names

    @cached_property
    def split(self):
        dataset = tiny_dataset()
        return dataset, [build_instance(dataset, self.seed + 10 + i) for i in range(self.train_worlds)], \
            build_instance(dataset, self.seed)

    @cached_property
    def fits(self):
        from ..contracts.learner import TrainSplit
        from ..spec.config import ProblemSpec

        self.signature  # noqa: B018 (a wrong fit is not called)
        dataset, instances, unseen = self.split
        fields = getattr(getattr(self.cls, "Params", None), "model_fields", {})
        given = {**{k: v for k, v in QUICK.items() if k in fields}, **(self.params or {})}
        spec = ProblemSpec(kind="hidden_unc", T=4)

        def fitted():
            learner = self.cls(**given, random_state=self.seed)
            if any(k.endswith("_") and not k.startswith("_") for k in vars(learner)):
                self.found.append("__init__ sets fitted attributes (names ending in '_'): fit does the work")
            out = learner.fit(TrainSplit(tuple(instances), frozenset({unseen.key}), dataset=dataset), spec,
                              progress=lambda m: None)
            if out is not learner:
                self.found.append("fit does not return self")
            return learner

        try:
            return fitted(), fitted(), spec
        except Exception as exc:
            raise Broken(f"fit fails: {type(exc).__name__}: {str(exc)[:200]}") from None

    @cached_property
    def policy(self):
        from ..contracts.policy import Policy

        policy = getattr(self.fits[0], "policy_", None)
        if not isinstance(policy, Policy):
            raise Broken(f"policy_ is {type(policy).__name__}, not a harness.Policy")
        return policy

    @cached_property
    def history(self):
        history = getattr(self.fits[0], "history_", None)
        if not (isinstance(history, list) and all(isinstance(h, dict) for h in history)
                and any("validation" in h for h in history)):
            raise Broken("history_ must be a list of dicts, with a 'validation' score in at least one")
        return history


def _refuses_a_test_world(c: _Learner) -> list[str]:
    from ..contracts.learner import TrainSplit
    from ..errors import FairnessError

    _, instances, unseen = c.split
    try:
        TrainSplit((instances[0], unseen), frozenset({unseen.key}))
    except FairnessError:
        return []
    return ["TrainSplit accepted a test world (the harness's own guard is broken)"]


def _json_history(c: _Learner) -> list[str]:
    import json

    try:
        json.dumps(c.history, default=float)
    except (TypeError, ValueError) as exc:
        return [f"history_ is not JSON-serialisable: {exc}"]
    return []


def _best_iteration(c: _Learner) -> list[str]:
    best = getattr(c.fits[0], "best_iteration_", "missing")
    if best == "missing" or not (best is None or (isinstance(best, int) and 1 <= best <= len(c.history))):
        return [f"best_iteration_ must be None or 1..{len(c.history)} (got {best!r})"]
    return []


def _pickles(c: _Learner) -> list[str]:
    import pickle

    policy = c.policy
    try:
        pickle.dumps(policy)
    except Exception as exc:
        return [f"policy_ does not pickle (the harness stores it): {type(exc).__name__}: {exc}"]
    return []


def _same_choices(c: _Learner) -> list[str]:
    from ..belief import belief_factory
    from ..contracts.problem import Problem
    from ..episode import run_episode

    first, second, spec = c.fits
    c.policy  # noqa: B018 (a policy_ that is not a Policy is not played)
    unseen = c.split[2]
    try:
        runs = [run_episode(learner.policy_, unseen, Problem(spec, unseen.distances), c.seed,
                            belief_factory(None) if learner.policy_.needs_belief else None).nodes
                for learner in (first, second)]
    except Exception as exc:
        return [f"policy_ fails on an unseen world: {type(exc).__name__}: {str(exc)[:200]}"]
    return [] if runs[0] == runs[1] else [f"the same random_state gave different choices {runs[0]} and {runs[1]}"]


def learner_checks(policy_id: str, params: dict | None = None, seed: int = 0, train_worlds: int = 3) -> list[Rule]:
    """The learner contract's rules for `policy_id`."""
    c = _Learner(policy_id, params, seed, train_worlds)

    def fitting():
        c.fits  # noqa: B018
        return list(dict.fromkeys(c.found))

    def same_validation():
        second = c.fits[1]
        same = [h.get("validation") for h in c.history] == [h.get("validation") for h in (second.history_ or [])]
        return [] if same else ["the same random_state gave different validation scores"]

    return [Rule("is a learner class", lambda: [] if c.cls else []),
            Rule("has a strict Params", lambda: [LOOSE_PARAMS] if is_loose(getattr(c.cls, "Params", None)) else []),
            Rule("has the fit signature", lambda: [] if c.signature else []),
            Rule("TrainSplit refuses a test world", lambda: _refuses_a_test_world(c)),
            Rule("fits in fit and returns self", fitting),
            Rule("learns a non-clairvoyant Policy",
                 lambda: ["policy_ is clairvoyant: a learned policy must act on the observation alone"]
                 if c.policy.clairvoyant else []),
            Rule("keeps a history with validation scores", lambda: [] if c.history else []),
            Rule("its history is JSON", lambda: _json_history(c)),
            Rule("names its best iteration", lambda: _best_iteration(c)),
            Rule("the same seed gives the same validation", same_validation),
            Rule("its policy pickles", lambda: _pickles(c)),
            Rule("the same seed gives the same choices", lambda: _same_choices(c))]


def learner_problems(policy_id: str, params: dict | None = None, seed: int = 0, train_worlds: int = 3) -> list[str]:
    """Every broken rule of the learner contract (`learner_checks`)."""
    return problems_of(learner_checks(policy_id, params, seed, train_worlds))


def check_learner(policy_id: str, params: dict | None = None, seed: int = 0) -> None:
    """Check the learner contract (`learner_checks`); raises `ContractError` listing every
    broken rule."""
    problems = learner_problems(policy_id, params, seed)
    if problems:
        raise ContractError(f"learner {policy_id!r}", problems)
