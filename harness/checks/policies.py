"""The policy contract, rule by rule: a `Policy` (or `Learner`) class with a strict
`Params`; on tiny 2D worlds (unconstrained and budgeted) it returns feasible integer nodes
without being handed the world (unless clairvoyant), the same ones for the same episode
seed. A learner's rules are `learners.learner_checks`."""

from __future__ import annotations

from functools import cached_property

from ..sensing.instance import build_instance
from ..spec.suite import LOOSE_PARAMS, is_loose
from .rules import Broken, ContractError, Rule, problems_of, resolved_class, tiny_dataset


class _Policy:
    def __init__(self, policy_id, params, seed):
        self.id, self.params, self.seed = policy_id, params, seed

    @cached_property
    def cls(self):
        from ..contracts.learner import Learner
        from ..contracts.policy import Policy

        return resolved_class(self.id, lambda cls: issubclass(cls, (Policy, Learner)),
                              lambda cls: f"{self.id!r} resolves to {cls!r:.80}, not a Policy or Learner class")

    @cached_property
    def instance(self):
        return build_instance(tiny_dataset(), self.seed)


def _episodes(p: _Policy, spec) -> list[str]:
    """The same episode twice: feasible nodes (the episode loop checks them), the same ones."""
    from ..belief import belief_factory
    from ..contracts.problem import Problem
    from ..episode import run_episode

    try:
        runs = []
        for _ in range(2):
            policy = p.cls(**(p.params or {}))
            factory = belief_factory(None) if policy.needs_belief else None
            runs.append(run_episode(policy, p.instance, Problem(spec, p.instance.distances), p.seed, factory).nodes)
    except Exception as exc:
        return [f"{spec.kind}: an episode fails: {type(exc).__name__}: {str(exc)[:200]}"]
    if runs[0] != runs[1]:
        return [f"{spec.kind}: the same episode seed gave different nodes {runs[0]} and {runs[1]} "
                "(use only the rng that reset gives)"]
    return []


def policy_checks(policy_id: str, params: dict | None = None, seed: int = 0) -> list[Rule]:
    """The policy contract's rules for `policy_id` (a learner's: `learner_checks`)."""
    from ..contracts.learner import is_learner
    from ..spec.config import ProblemSpec
    from .learners import learner_checks

    p = _Policy(policy_id, params, seed)
    head = [Rule("is a Policy or Learner class", lambda: [] if p.cls else []),
            Rule("has a strict Params", lambda: [LOOSE_PARAMS] if is_loose(getattr(p.cls, "Params", None)) else [])]
    try:
        learner = is_learner(p.cls)
    except Broken:
        return head
    if learner:
        return head + [r for r in learner_checks(policy_id, params, seed) if r.name not in {x.name for x in head}]
    return head + [Rule(f"plays {kind} feasibly and deterministically",
                        lambda spec=spec: _episodes(p, spec))
                   for kind, spec in (("hidden_unc", ProblemSpec(kind="hidden_unc", T=4)),
                                      ("hidden_con", ProblemSpec(kind="hidden_con", T=4, budget=8.0)))]


def policy_problems(policy_id: str, params: dict | None = None, seed: int = 0) -> list[str]:
    """Every broken rule of the policy contract (`policy_checks`)."""
    return problems_of(policy_checks(policy_id, params, seed))


def check_policy(policy_id: str, params: dict | None = None, seed: int = 0) -> None:
    """Check the policy contract (`policy_checks`); raises `ContractError` listing every
    broken rule."""
    problems = policy_problems(policy_id, params, seed)
    if problems:
        raise ContractError(f"policy {policy_id!r}", problems)
