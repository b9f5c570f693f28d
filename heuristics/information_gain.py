"""The information-gain heuristics (Isler et al., ICRA 2016, as the paper's baselines):
`argmax_v m(v)/sum_u m(u) - lambda * d(prev, v)/sum_u d(prev, u)` over the feasible
nodes, for one metric `m` on the current belief. `lambda` defaults to 0 for unconstrained
problems and to `DEFAULT_CONSTRAINED_LAMBDA` when there is a travel budget. Every metric
registered as a plug-in (`harness.contracts.metric`) is a heuristic of the same id: its class is made
here on first use (`module.__getattr__`), so it pickles by name like the built-ins."""

from __future__ import annotations

import numpy as np
from pydantic import ConfigDict, Field

from harness import DEFAULT_CONSTRAINED_LAMBDA, default_penalty  # noqa: F401 (public name)
from harness import heuristic_scores, METRICS, Observation, Params as PluginParams, Policy


class Params(PluginParams):
    model_config = ConfigDict(populate_by_name=True)
    motion_penalty: float | None = Field(None, alias="lambda", ge=0.0, le=100.0,
                                         description="weight of the normalised travel distance")


class InformationGainPolicy(Policy):
    needs_belief = True
    Params = Params
    metric = "average_entropy"

    def reset(self, rng, graph, problem) -> None:
        super().reset(rng, graph, problem)
        penalty = self.params.motion_penalty
        self.penalty_ = penalty if penalty is not None else default_penalty(problem.budget)
        self.column_ = METRICS.index(self.metric) if self.metric in METRICS else None

    def scores(self, obs: Observation, candidates: np.ndarray) -> np.ndarray:
        if self.column_ is not None:
            values = obs.belief.ig_nodes(candidates)[:, self.column_]
        else:
            values = obs.belief.metric_values(candidates, (self.metric,))[:, 0]
        return heuristic_scores(values, obs.graph.distances[obs.current, candidates], self.penalty_)

    def act(self, obs: Observation, world=None) -> int:
        candidates = np.flatnonzero(obs.feasible)
        return int(candidates[np.argmax(self.scores(obs, candidates))])  # ties: lowest index


def _metric_policy(name: str) -> type:
    """The policy class of one metric, named as its module attribute (so it pickles)."""
    class_name = name.title().replace("_", "")
    return type(class_name, (InformationGainPolicy,), {"metric": name, "__module__": __name__,
                                                       "__doc__": f"Information-gain heuristic on `{name}`."})


AverageEntropy = _metric_policy("average_entropy")
OcclusionAware = _metric_policy("occlusion_aware")
UnobservedVoxel = _metric_policy("unobserved_voxel")
UnobservedEntropy = _metric_policy("unobserved_entropy")
RearSideVoxel = _metric_policy("rear_side_voxel")
RearSideEntropy = _metric_policy("rear_side_entropy")


def __getattr__(name: str):
    """The heuristic class of a plug-in metric `name` (a registered `harness.Metric`)."""
    from harness import registered

    if name.startswith("_") or name not in registered("metric"):
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    cls = type(name, (InformationGainPolicy,), {"metric": name, "__module__": __name__, "__qualname__": name,
                                                 "__doc__": f"Information-gain heuristic on the plug-in `{name}`."})
    globals()[name] = cls
    return cls
