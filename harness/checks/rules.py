"""Named rules: a `Rule` is a name and a function that returns the problems it finds (an
empty list when the rule holds). Rules of one contract share what they measure through a
context whose parts are built once, on first use; a part that cannot be built is the
problem of every rule that needs it (named once in a report)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable


class ContractError(AssertionError):
    """A plug-in breaks its contract; `problems` lists every broken rule."""

    def __init__(self, subject: str, problems: list[str]):
        self.problems = list(problems)
        super().__init__(f"{subject} breaks {len(problems)} rule(s):\n" + "\n".join(f"  - {p}" for p in problems))


class Broken(Exception):
    """A part of a check's context cannot be built: the message is the problem."""


def resolved_class(policy_id: str, accepts, refusal):
    """The class registered as policy `policy_id`, if `accepts(cls)`; else `Broken` with
    `refusal(cls)` (the part every policy or learner rule needs)."""
    from .. import registry
    from ..errors import HarnessError

    try:
        cls = registry.resolve("policy", policy_id)
    except HarnessError as exc:
        raise Broken(str(exc)) from None
    if not (isinstance(cls, type) and accepts(cls)):
        raise Broken(refusal(cls))
    return cls


@dataclass(frozen=True)
class Rule:
    name: str
    check: Callable[[], list]

    def problems(self) -> list[str]:
        try:
            return list(self.check())
        except Broken as exc:
            return [str(exc)]

    def assert_holds(self) -> None:
        found = self.problems()
        if found:
            raise ContractError(f"rule {self.name!r}", found)


def broken_rules(rules) -> list[tuple[str, list[str]]]:
    """(rule name, its problems) for each rule of `rules` that does not hold; a problem
    that an earlier rule already reported (a part none of them could build) is not
    repeated."""
    seen, out = set(), []
    for rule in rules:
        found = [p for p in rule.problems() if p not in seen]
        seen.update(found)
        if found:
            out.append((rule.name, found))
    return out


def problems_of(rules) -> list[str]:
    return [p for _, found in broken_rules(rules) for p in found]


def tiny_dataset():
    """16 uniform nodes on a 2D parallel-lines world: what the policy and learner rules
    play on (fast enough to run a contract on)."""
    from ..spec.config import DatasetSpec, PoseGraphSpec
    from ..spec.suite import resolve_dataset

    return resolve_dataset(DatasetSpec(name="check", world="parallel_lines", dimension=2, test=1,
                                       pose_graph=PoseGraphSpec(kind="uniform", n=16, look="random",
                                                                lo=(-4.0, -4.0, 0.5), hi=(4.0, 4.0, 0.5))), None)
