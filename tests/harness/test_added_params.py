"""A parameter added to a released plug-in with `harness.contracts.params.added` keys nothing while
it holds its default: the validated parameters, and so the episodes' and models' keys, are
those of the plug-in before it had the parameter; set to another value, it keys them."""

from harness.spec.config import PolicySpec
from harness.contracts.params import Params, added
from harness.spec.validation import validate_params


class Before(Params):
    lam: float = 0.5


class After(Params):
    lam: float = 0.5
    ranges: tuple[float, float] = added((0.0, 1.0))
    sweep: bool = added(False, description="a new switch")


def test_an_added_parameter_at_its_default_keys_nothing():
    before = validate_params(Before, {"lam": 0.7}, "params")
    assert validate_params(After, {"lam": 0.7}, "params") == before
    assert validate_params(After, {"lam": 0.7, "ranges": [0.0, 1.0], "sweep": False}, "params") == before
    assert PolicySpec(id="x", params=validate_params(After, {"lam": 0.7}, "params")) == PolicySpec(id="x", params=before)


def test_an_added_parameter_set_otherwise_keys_its_results():
    changed = validate_params(After, {"lam": 0.7, "sweep": True}, "params")
    assert changed == {"lam": 0.7, "sweep": True}
    assert After(**changed).ranges == (0.0, 1.0)
