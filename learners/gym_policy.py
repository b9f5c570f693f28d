"""`gym_policy`: any agent `obs -> action` trained on the Gymnasium environment
(`harness.gym`), evaluated by the harness like every other policy. The agent sees the
environment's observation dict (`features`, `action_mask`, optionally `belief`), built
from the policy's `Observation` by the same function the environment uses, so an agent
behaves the same in both. `agent` is `module:attr` naming a callable `obs -> action`, an
object with `predict(obs)` (stable-baselines3 style: `(action, state)` or an action), or
a class made with `agent_params` that is one of those."""

from __future__ import annotations

import numpy as np
from typing import Literal

from pydantic import ConfigDict, Field, field_validator

from harness import FeatureSpec, gym_observation, load_entry_point, Observation, Params as PluginParams, Policy


class Params(PluginParams):
    agent: str = Field(description="'module:attr' of the agent (a callable, an object with predict, or a class)")
    agent_params: dict = Field(default_factory=dict, description="keyword arguments when `agent` is a class")
    belief_grid: bool = Field(False, description="give the agent the belief grid too")
    relative_features: bool = Field(False, description="the six relative metric columns too (21 features)")
    features: Literal["paper", "extended"] = Field("paper", description="the named feature set (as the environment's)")
    measurement: bool = Field(False, description="the current measurement too: ranges, hit, points, pose")

    @field_validator("agent")
    @classmethod
    def _loadable(cls, value: str) -> str:
        if ":" not in value:
            raise ValueError(f"{value!r} is not 'module:attr'")
        try:
            agent = load_entry_point(value)
        except Exception as exc:  # PluginError: one line
            raise ValueError(str(exc)) from None
        if not callable(agent) and not hasattr(agent, "predict"):
            raise ValueError(f"{value!r} is neither callable nor has predict()")
        return value


class GymPolicy(Policy):
    needs_belief = True
    loads_code = True  # its agent's module, which may be a plug-in
    Params = Params

    @classmethod
    def warm_models(cls) -> None:
        """What its observations need in each episode's process, loaded once in the fork
        server: the motion features' rotations (scipy.spatial, imported lazily there)."""
        import scipy.spatial.transform  # noqa: F401

    def reset(self, rng, graph, problem) -> None:
        super().reset(rng, graph, problem)
        agent = load_entry_point(self.params.agent)
        if isinstance(agent, type):
            agent = agent(**self.params.agent_params)
        self.agent_ = agent

    def act(self, obs: Observation, world=None) -> int:
        observation = gym_observation(obs, self.params.belief_grid,
                                      FeatureSpec(self.params.features, self.params.relative_features),
                                      self.params.measurement)
        if hasattr(self.agent_, "predict"):
            action = self.agent_.predict(observation)
            action = action[0] if isinstance(action, tuple) else action
        else:
            action = self.agent_(observation)
        action = np.asarray(action)
        return int(action) if action.ndim == 0 and np.issubdtype(action.dtype, np.integer) else action.item()
