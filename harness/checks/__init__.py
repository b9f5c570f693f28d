"""Contract checks that ship with the harness (public API), as Gymnasium ships `check_env`
and scikit-learn `check_estimator`: each rule of a contract is a named check, one function
each; `world_checks`, `policy_checks` and `learner_checks` yield them, `check_world`,
`check_policy` and `check_learner` run them all and report every broken rule in one list,
and `parametrize_with_checks` makes them pytest cases in a plug-in author's own tests."""

from __future__ import annotations

from .rules import ContractError, Rule, broken_rules
from .worlds import COVERAGE_FLOOR, check_world, world_checks, world_problems
from .policies import check_policy, policy_checks, policy_problems
from .learners import QUICK, check_learner, learner_checks, learner_problems

__all__ = ["COVERAGE_FLOOR", "QUICK", "ContractError", "Rule", "broken_rules", "check_learner", "check_policy",
           "check_world", "learner_checks", "learner_problems", "parametrize_with_checks", "policy_checks",
           "policy_problems", "world_checks", "world_problems"]


def parametrize_with_checks(rules):
    """A pytest decorator that runs each named rule of `rules` (`world_checks(...)`,
    `policy_checks(...)` or `learner_checks(...)`) as a test case of its own:

        @parametrize_with_checks(world_checks("my_world", dimension=2))
        def test_my_world(rule):
            rule.assert_holds()
    """
    import pytest

    rules = list(rules)
    return pytest.mark.parametrize("rule", rules, ids=[r.name for r in rules])
