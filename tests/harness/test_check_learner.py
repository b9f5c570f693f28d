"""check_learner: the built-in learners and the example pass; each broken rule of a
hand-broken learner is named."""

import random

import numpy as np
import pytest

from harness.checks import ContractError, check_learner, learner_problems
from harness.contracts.learner import Learner
from harness.contracts.policy import Policy
from learners.aggrevate import RewardAgg
from tests.conftest import ROOT, run_cli


@pytest.mark.parametrize("learner_id", ["reward_agg", "qval_agg", "reward_ft", "qval_ft"])
def test_builtin_learners_pass(learner_id):
    check_learner(learner_id)


class _First(Policy):
    def act(self, obs, world=None):
        return int(np.flatnonzero(obs.feasible)[0])


class _Peeking(_First):
    clairvoyant = True


class NotSelf(Learner):
    def fit(self, train, problem, oracle=None, belief_spec=None, progress=None):
        self.policy_, self.history_, self.best_iteration_ = _First(), [{"validation": 0.5}], 1
        return None


class Clairvoyant(Learner):
    def fit(self, train, problem, oracle=None, belief_spec=None, progress=None):
        self.policy_, self.history_, self.best_iteration_ = _Peeking(), [{"validation": 0.5}], 3
        return self


class Moody(Learner):
    """Ignores random_state: the global random module picks its validation score."""

    def fit(self, train, problem, oracle=None, belief_spec=None, progress=None):
        self.policy_, self.history_, self.best_iteration_ = _First(), [{"validation": random.random()}], None
        return self


class Eager(RewardAgg):
    """Fits in __init__."""

    def __init__(self, **params):
        super().__init__(**params)
        self.policy_ = _First()


class WrongFit(Learner):
    def fit(self, worlds, spec):
        return self


@pytest.mark.parametrize("name, expected", [
    ("NotSelf", "fit does not return self"),
    ("Clairvoyant", "policy_ is clairvoyant"),
    ("Clairvoyant", "best_iteration_ must be None or 1..1 (got 3)"),
    ("Moody", "the same random_state gave different validation scores"),
    ("Eager", "__init__ sets fitted attributes"),
    ("WrongFit", "fit must be fit(self, train, problem, oracle=None, belief_spec=None, progress=None)"),
])
def test_each_broken_rule_is_named(name, expected):
    problems = learner_problems(f"{__name__}:{name}")
    assert any(expected in p for p in problems), problems
    with pytest.raises(ContractError):
        check_learner(f"{__name__}:{name}")


def test_not_a_learner():
    assert learner_problems("random") == ["'random' is not a learner class (is_learner = True, a harness.Learner)"]


def test_the_check_command_runs_learners():
    done = run_cli("check", "knn_agg", "--plugins", "knn", cwd=ROOT / "examples")
    assert done.returncode == 0 and done.stdout.strip().splitlines()[-1] == "knn_agg: no broken rules", done.stdout + done.stderr


from harness.checks import learner_checks, parametrize_with_checks  # noqa: E402


@parametrize_with_checks(learner_checks("reward_ft"))
def test_a_learner_rule_as_a_test_case_of_its_own(rule):
    """What a plug-in author writes in their own tests: each rule a pytest case."""
    rule.assert_holds()


def test_a_broken_rule_fails_its_own_case_only():
    rules = {r.name: r for r in learner_checks(f"{__name__}:NotSelf")}
    with pytest.raises(ContractError, match="fit does not return self"):
        rules["fits in fit and returns self"].assert_holds()
    rules["its policy pickles"].assert_holds()
