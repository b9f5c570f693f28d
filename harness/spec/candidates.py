"""Candidate sets in a suite: a policy parameter given as a list of values where the
parameter takes one value (`rollins: [40, 80]`, `regressor_params: {n_estimators: [40,
100]}`, `lambda: [0.0, 0.5]`). The policy is then tuned on the train split
(`harness.running.tuning`); its resolved parameters hold the grid under `tune`."""

from __future__ import annotations

import itertools
import typing

TUNE_KEY = "tune"  # resolved params of a tuned policy: {"tune": [candidate params, ...]}
MAX_CANDIDATES = 64


def _takes_a_list(field) -> bool:
    annotation = field.annotation
    kinds = [annotation, *typing.get_args(annotation)]
    return any(typing.get_origin(k) in (list, tuple) or k in (list, tuple) for k in kinds)


def candidate_grid(params_model, params: dict) -> list[dict] | None:
    """The candidates of `params` (a list where the schema takes a scalar, at the top
    level or inside a dict-valued parameter), as a list of plain parameter dicts in a
    fixed order; None when nothing is a candidate set."""
    fields = {}
    for name, field in (params_model.model_fields if params_model else {}).items():
        fields[name] = field
        if field.alias:
            fields[field.alias] = field
    axes = []  # (top-level key, nested key or None, values)
    for key in sorted(params):
        value = params[key]
        field = fields.get(key)
        if isinstance(value, list) and field is not None and not _takes_a_list(field):
            axes.append((key, None, value))
        elif isinstance(value, dict) and field is not None and \
                (field.annotation is dict or typing.get_origin(field.annotation) is dict):
            axes += [(key, inner, value[inner]) for inner in sorted(value) if isinstance(value[inner], list)]
    if not axes:
        return None
    size = 1
    for _, _, values in axes:
        size *= len(values)
        if size > MAX_CANDIDATES:
            return [None] * (MAX_CANDIDATES + 1)  # refused by the caller before anything is built
    grid = []
    for combination in itertools.product(*(values for _, _, values in axes)):
        candidate = {k: (dict(v) if isinstance(v, dict) else v) for k, v in params.items()}
        for (key, inner, _), choice in zip(axes, combination):
            if inner is None:
                candidate[key] = choice
            else:
                candidate[key][inner] = choice
        grid.append(candidate)
    return grid


def is_tuned(policy_spec) -> bool:
    """Whether a policy spec's parameters are candidates to tune on validation worlds."""
    return TUNE_KEY in policy_spec.params


def is_trained(policy_spec) -> bool:
    """Whether a policy is fitted on a dataset's train split before it plays: a learner,
    or a policy whose parameters are tuned (its stored model is the choice). The one test
    planning, the runner and the suite's checks share."""
    from .. import registry
    from ..contracts.learner import is_learner

    return is_learner(registry.resolve("policy", policy_spec.id)) or is_tuned(policy_spec)


