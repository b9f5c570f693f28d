"""Making a policy for an episode: from its spec, or the trained policy a learner stored."""

from __future__ import annotations

import importlib
import os
import sys

from .. import registry

_MODELS: dict[str, object] = {}

# modules that moved into subpackages: a model stored before names its classes by the old
# module (a hallucinating oracle's model holds the suite's dataset spec)
MOVED = {f"harness.{name}": f"harness.{package}.{name}" for package, names in (
    ("containment", ("bwrap", "child", "limits", "plugin_probe", "relay", "sandbox")),
    ("contracts", ("learner", "meshes", "metric", "params", "policy", "problem", "scene", "world")),
    ("spec", ("candidates", "config", "measures", "memory", "suite", "validation"))) for name in names}


def load_model(file):
    """The object joblib stored in `file` (a path or an open file), its classes found where
    they live now when the model named a module that has since moved (`MOVED`)."""
    import joblib

    start = file.tell() if hasattr(file, "tell") else None
    while True:
        try:
            return joblib.load(file)
        except ModuleNotFoundError as exc:
            if exc.name not in MOVED or exc.name in sys.modules:
                raise
            sys.modules[exc.name] = importlib.import_module(MOVED[exc.name])  # the old name, for the unpickler
            if start is not None:
                file.seek(start)


def make_policy(policy_spec, model_path: str | None = None, descriptor: int | None = None):
    """A fresh policy from its spec, or the trained policy stored at `model_path` (read from
    the open `descriptor` of it where one is given: a forked policy process sees no path)."""
    if model_path is not None:
        import copy

        if model_path not in _MODELS:
            if descriptor is None:
                _MODELS[model_path] = load_model(model_path)
            else:
                with os.fdopen(os.dup(descriptor), "rb") as f:
                    _MODELS[model_path] = load_model(f)
        model = _MODELS[model_path]
        from .tuning import Chosen

        if isinstance(model, Chosen):  # a tuned choice of a policy the harness does not import
            return registry.resolve("policy", model.policy_id)(**model.params)
        return copy.copy(model)
    return registry.resolve("policy", policy_spec.id)(**policy_spec.params)
