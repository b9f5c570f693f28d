"""A Gymnasium environment over any dataset of the harness (`pip install
infogather-bench[gym]`). Importing this module registers:

- `infogather/OfficeDesk-v0`, `infogather/Forest-v0`, `infogather/Blocks-v0`,
  `infogather/ParallelLines-v0`, `infogather/DeskObjects-v0`, `infogather/Monastery-v0`,
  `infogather/MeshFile-v0`, `infogather/TumRgbd-v0`: a built-in world (`dimension=2|3`,
  `problem`, `pose_graph`, `params` keyword arguments as in a suite's dataset; the last two
  need `params: {path: ...}`);
- `infogather/Suite-v0`: a dataset of a suite file (`suite=PATH, dataset=NAME`).

Action: the node index (`Discrete(|A|)`). Observation (a dict): `features` (|A|, F)
float32, row i the feature vector of node i (`harness.belief.features.feature_names`,
F = 15 for `features="paper"`, 32 for `"extended"`, 6 more with `relative_features`), zero rows where node i is not feasible;
`action_mask` (|A|,) int8 of the feasible nodes; with `belief_grid=True` also `belief`,
the occupancy probabilities on the voxel grid; with `measurement=True` also the current
node's measurement: `ranges` (the depth image in metres along each pixel's ray, or the
laser's ranges), `hit` (which rays hit), `points` (R, 3), the rays' ends in the world frame
(this step's point cloud where `hit`), and `pose` (4, 4), the sensor's camera-to-world. Reward: the normalised marginal coverage
gain of the step (the harness's reward). Terminated at T or when the budget leaves no
feasible node; never truncated. An infeasible action is not an error: the robot stays,
nothing is measured, the reward is 0 and the step counts (`info["invalid_action"]`).

Worlds are the harness's: world i of `split` has the seed the harness derives from
`root_seed` (a suite's `seed`), so `reset(options={"world": i})` is the same world a
suite evaluates; without the option the world is drawn from the environment's generator
(seeded by `reset(seed=...)`). The default split is `train`: an agent trained on the test
split would break the benchmark's fairness rule, so `split="test"` is refused unless
`allow_test=True` says that a finished agent is being evaluated."""

from __future__ import annotations

from collections import OrderedDict
from pathlib import Path

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - the optional extra is missing
    raise ImportError("harness.gym needs gymnasium: pip install 'infogather-bench[gym]'") from exc

from .belief import belief_factory
from .belief.features import FEATURE_SETS, FeatureSpec, gym_observation
from .spec.config import BeliefSpec, DatasetSpec, ProblemSpec, ResolvedDataset
from .episode import Episode
from .contracts.problem import Problem
from .seeding import derive_seed
from .sensing.instance import build_instance
from .spec.suite import load_suite, resolve_dataset

BUILTIN = {"OfficeDesk": "office_desk", "Forest": "forest", "Blocks": "blocks", "ParallelLines": "parallel_lines",
           "DeskObjects": "desk_objects", "Monastery": "monastery", "MeshFile": "mesh_file", "TumRgbd": "tum_rgbd"}
KEPT_INSTANCES = 16


def builtin_dataset(world: str, dimension: int = 3, params: dict | None = None, pose_graph: dict | None = None,
            problem: dict | None = None, name: str | None = None, worlds: int = 100, split: str = "train"):
    """A resolved dataset as a suite would declare it (`worlds` worlds in `split`)."""
    counts = {"train": worlds, "test": worlds} if split == "test" else {"train": worlds, "test": 1}
    spec = DatasetSpec(name=name or f"{world}_{dimension}d", world=world, dimension=dimension, params=params or {},
                       pose_graph=pose_graph, problem=ProblemSpec(**(problem or {"kind": "hidden_unc", "T": 10})),
                       **counts)
    return resolve_dataset(spec, None)


class InfoGatherEnv(gymnasium.Env):
    """One dataset as an environment (see the module text)."""

    metadata = {"render_modes": []}

    def __init__(self, data: ResolvedDataset, split: str = "train", root_seed: int = 0, worlds: int | None = None,
                 cache_dir: str | Path | None = None, belief: BeliefSpec | dict | None = None,
                 belief_grid: bool = False, relative_features: bool = False, features: str = "paper",
                 allow_test: bool = False, measurement: bool = False):
        if split not in ("train", "test"):
            raise ValueError(f"split must be 'train' or 'test' (got {split!r})")
        if split == "test" and not allow_test:
            raise ValueError("split='test' hands an agent the test worlds, which nothing trained may see; pass "
                             "allow_test=True to evaluate a finished agent there")
        if isinstance(root_seed, bool) or not isinstance(root_seed, (int, np.integer)) or \
                not 0 <= int(root_seed) < 2**63:
            raise ValueError(f"root_seed must be an integer in 0..2**63-1 (got {root_seed!r})")
        self.data, self.split, self.root_seed = data, split, int(root_seed)
        self.n_worlds = int(worlds if worlds is not None else getattr(data, split))
        if self.n_worlds < 1:
            raise ValueError(f"dataset {data.name!r} has no {split} worlds")
        self.cache_dir = Path(cache_dir) if cache_dir is not None else None
        self.belief_spec = belief if isinstance(belief, BeliefSpec) else BeliefSpec(**(belief or {}))
        self.belief_grid, self.measurement = bool(belief_grid), bool(measurement)
        if features not in FEATURE_SETS:
            raise ValueError(f"features must be one of {', '.join(FEATURE_SETS)} (got {features!r})")
        self.feature_spec = FeatureSpec(features, bool(relative_features))
        self._factory = belief_factory(self.belief_spec)
        self._instances: OrderedDict[int, object] = OrderedDict()
        first = self._instance(0)
        n = len(first.positions)
        self.action_space = spaces.Discrete(n)
        observation = {"features": spaces.Box(-np.inf, np.inf, (n, len(self.feature_spec.names())), np.float32),
                       "action_mask": spaces.MultiBinary(n)}
        if self.belief_grid:
            observation["belief"] = spaces.Box(0.0, 1.0, tuple(first.grid.shape), np.float32)
        if self.measurement:
            shape = tuple(first.image_shape)
            observation.update(ranges=spaces.Box(0.0, np.float32(first.max_range), shape, np.float32),
                               hit=spaces.MultiBinary(list(shape)),
                               points=spaces.Box(-np.inf, np.inf, (len(first.directions), 3), np.float32),
                               pose=spaces.Box(-np.inf, np.inf, (4, 4), np.float32))
        self.observation_space = spaces.Dict(observation)
        self.episode = None

    def world_seed(self, index: int) -> int:
        """The seed of world `index` of the split, as the harness derives it."""
        return derive_seed(self.root_seed, "world", self.data.name, self.split, int(index))

    def _instance(self, index: int):
        if index in self._instances:
            self._instances.move_to_end(index)
            return self._instances[index]
        instance = build_instance(self.data, self.world_seed(index), self.cache_dir)
        self._instances[index] = instance
        if len(self._instances) > KEPT_INSTANCES:
            self._instances.popitem(last=False)
        return instance

    def _observation(self) -> dict:
        return gym_observation(self.episode.observation(), self.belief_grid, self.feature_spec, self.measurement)

    def _info(self, **extra) -> dict:
        state = self.episode.state
        return {"world": self.world_index, "world_seed": self.world_seed(self.world_index), "t": state.t,
                "node": state.current, "travel": state.travel, "coverage": self.episode.cumulative[-1], **extra}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = options or {}
        index = options.get("world")
        if index is None:
            index = int(self.np_random.integers(self.n_worlds))
        if isinstance(index, bool) or not (isinstance(index, (int, np.integer)) and 0 <= index < self.n_worlds):
            raise ValueError(f"options['world'] must be a world index in 0..{self.n_worlds - 1} (got {index!r})")
        self.world_index = int(index)
        instance = self._instance(self.world_index)
        self.episode = Episode(instance, Problem(self.data.problem, instance.distances), True, self._factory)
        return self._observation(), self._info()

    def step(self, action):
        if self.episode is None:
            raise RuntimeError("call reset() before step()")
        if self.episode.done:
            raise RuntimeError("the episode has ended: call reset()")
        feasible = self.episode.problem.feasible(self.episode.state)
        if isinstance(action, np.ndarray) and action.shape == () and np.issubdtype(action.dtype, np.integer):
            action = action.item()  # a 0-d integer array is in the action space (Discrete.contains says so)
        valid = isinstance(action, (int, np.integer)) and not isinstance(action, bool) and \
            0 <= int(action) < len(feasible) and bool(feasible[int(action)])
        reward = self.episode.step(int(action)) if valid else self.episode.skip()
        return self._observation(), float(reward), bool(self.episode.done), False, \
            self._info(invalid_action=not valid)

    def action_masks(self) -> np.ndarray:
        """The feasible nodes as a bool mask (the convention of maskable RL agents)."""
        return self.episode.problem.feasible(self.episode.state)


def make_builtin(world: str, dimension: int = 3, params: dict | None = None, pose_graph: dict | None = None,
                 problem: dict | None = None, split: str = "train", worlds: int = 100, root_seed: int = 0, **kwargs):
    return InfoGatherEnv(builtin_dataset(world, dimension, params, pose_graph, problem, worlds=worlds, split=split),
                         split=split, root_seed=root_seed, worlds=worlds, **kwargs)


def make_from_suite(suite: str | Path, dataset: str, split: str = "train", **kwargs):
    """The environment of dataset `dataset` of a suite file (its seed, problem, belief)."""
    resolved = load_suite(suite)
    names = [d.name for d in resolved.datasets]
    if dataset not in names:
        raise ValueError(f"suite {str(suite)!r} has no dataset {dataset!r} (it has {names})")
    if resolved.suite.sealed and split == "test":
        raise ValueError(f"suite {str(suite)!r} is sealed: its test worlds depend on a secret key (docs/isolation.md)")
    kwargs.setdefault("belief", resolved.suite.belief)
    return InfoGatherEnv(resolved.datasets[names.index(dataset)], split=split, root_seed=resolved.suite.seed,
                         **kwargs)


def register_envs() -> None:
    for name, world in BUILTIN.items():
        env_id = f"infogather/{name}-v0"
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point="harness.gym:make_builtin", kwargs={"world": world})
    if "infogather/Suite-v0" not in gymnasium.registry:
        gymnasium.register("infogather/Suite-v0", entry_point="harness.gym:make_from_suite")


register_envs()
