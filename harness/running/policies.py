"""Making a policy for an episode: from its spec, or the trained policy a learner stored."""

from __future__ import annotations

import os

from .. import registry

_MODELS: dict[str, object] = {}


def make_policy(policy_spec, model_path: str | None = None, descriptor: int | None = None):
    """A fresh policy from its spec, or the trained policy stored at `model_path` (read from
    the open `descriptor` of it where one is given: a forked policy process sees no path)."""
    if model_path is not None:
        import copy

        import joblib

        if model_path not in _MODELS:
            if descriptor is None:
                _MODELS[model_path] = joblib.load(model_path)
            else:
                with os.fdopen(os.dup(descriptor), "rb") as f:
                    _MODELS[model_path] = joblib.load(f)
        model = _MODELS[model_path]
        from .tuning import Chosen

        if isinstance(model, Chosen):  # a tuned choice of a policy the harness does not import
            return registry.resolve("policy", model.policy_id)(**model.params)
        return copy.copy(model)
    return registry.resolve("policy", policy_spec.id)(**policy_spec.params)
