"""Validation of plug-in parameters against their `Params` models, with one-line errors
that name the place in the suite file (`ConfigError`)."""

from __future__ import annotations

import sys

from pydantic import BaseModel, ValidationError

from .candidates import MAX_CANDIDATES, TUNE_KEY, candidate_grid
from ..errors import MAX_ECHO, ConfigError, shorten
from ..contracts.learner import Learner
from ..contracts.params import keyed
from ..contracts.policy import Policy


def _location(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            name = str(part)
            out += ("." if out else "") + (name if len(name) <= 60 else name[:57] + "...")
    return out or "<top level>"


def format_validation_error(exc: ValidationError, prefix: str = "") -> str:
    errors = exc.errors(include_url=False)
    first = errors[0]
    loc = tuple(p for p in first["loc"] if not str(p).startswith("function-after"))
    where = prefix + _location(loc) if loc else (prefix.rstrip(".") or "<top level>")
    message = first["msg"].removeprefix("Value error, ")[:MAX_ECHO]
    text = f"{where}: {message}"
    if first["type"] not in ("missing", "extra_forbidden") and "input" in first and not isinstance(first["input"], dict):
        text += f" (got {shorten(first['input'])})"
    if first["type"] == "extra_forbidden":
        text = f"{where}: unknown key"
    if len(errors) > 1:
        text += f" (and {len(errors) - 1} more problem{'s' if len(errors) > 2 else ''})"
    return text


_WARNED: set = set()
LOOSE_PARAMS = "Params does not refuse unknown keys (a typo would be ignored): subclass harness.contracts.params.Params"


def is_loose(model) -> bool:
    """Whether a plug-in's Params class accepts unknown keys."""
    return model is not None and model.model_config.get("extra") != "forbid"


def warn_if_loose(model, kind: str, id: str) -> None:
    """One line on stderr (once per class) when a plug-in's Params accepts unknown keys:
    a typo in the suite would then be ignored silently."""
    if is_loose(model) and model not in _WARNED:
        _WARNED.add(model)
        print(f"warning: {kind} {id!r}: its {LOOSE_PARAMS}", file=sys.stderr)


def validate_params(model: type[BaseModel], params: dict, where: str, base_dir: str | None = None) -> dict:
    try:
        dumped = model.model_validate(dict(params), context={"base_dir": base_dir}).model_dump(mode="json")
        return keyed(model, dumped)  # an `added` parameter at its default keys nothing
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, where + ".")) from None
    except TypeError as exc:
        raise ConfigError(where, str(exc)) from None


def policy_params(policy_cls, policy_id: str, given: dict, where: str) -> dict:
    """The validated parameters of a policy entry (defaults filled), or its candidate grid
    under `TUNE_KEY`; a `ConfigError` names the place. A policy whose module runs only in
    its own process (`registry.register_remote`) is validated there."""
    if getattr(policy_cls, "remote", None) is not None:
        return policy_cls.remote.validate(policy_id, given, where)
    if not (isinstance(policy_cls, type) and issubclass(policy_cls, (Policy, Learner))):
        raise ConfigError(f"{where}.id", "is not a Policy or Learner class", policy_id)
    params_model = getattr(policy_cls, "Params", None)
    warn_if_loose(params_model, "policy", policy_id)
    if params_model is None and given:
        raise ConfigError(f"{where}.params", f"policy {policy_id!r} takes no parameters", sorted(given))
    grid = candidate_grid(params_model, given)
    if grid is None:
        return validate_params(params_model, given, f"{where}.params") if params_model else {}
    if not grid or len(grid) > MAX_CANDIDATES:
        got = len(grid) if len(grid) <= MAX_CANDIDATES else f"more than {MAX_CANDIDATES}"
        raise ConfigError(f"{where}.params", f"a candidate grid needs 1 to {MAX_CANDIDATES} combinations (got {got})")
    return {TUNE_KEY: [validate_params(params_model, c, f"{where}.params") for c in grid]}
