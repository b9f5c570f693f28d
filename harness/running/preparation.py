"""The pose graph's geometry a policy process is sent (`SensorGeometry`: poses, sensor
and grid, no world content), and what a fork server prepares once, for every policy
process it forks: the belief's
compiled kernels (`warm_belief_kernels`, also run by `harness.warmup` and by a worker
before its first sandboxed policy), the kernels of the plug-in metrics its policies ask
for (`warm_plugin_metrics`), the current pose graph's rays
(`prepared_node_rays`) and its geometry (`prepare_geometry`), which a policy process
forked from it is not sent; and, in each process forked ahead of its episode, a fresh
belief of it (`build_ahead`), which the episode takes (`fresh_belief`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SensorGeometry:
    """What a belief needs besides measurements: known to the robot before it moves."""

    grid: object
    directions: np.ndarray
    image_shape: tuple
    max_range: float
    positions: np.ndarray
    rotations: np.ndarray


def sensor_geometry(instance) -> SensorGeometry:
    """The part of an instance a policy process is sent (copies; no world content)."""
    return SensorGeometry(instance.grid, np.array(instance.directions), tuple(instance.image_shape),
                          float(instance.max_range), np.array(instance.positions), np.array(instance.rotations))


_WARMED: set = set()
_PREPARED: dict = {}  # "geometry": the current pose graph's; "spec": (its belief spec,) where a belief is
# built ahead, else None; "belief": (that spec's repr, a belief built ahead)


def _synthetic_scan(belief, geometry, node: int) -> None:
    """Integrate into `belief` a made-up scan from `node` (every other ray a return at 0.9
    of the range): what compiles a belief's kernels, without any world content."""
    rays = len(geometry.directions)
    ranges = np.full(rays, 0.9 * geometry.max_range, np.float32)
    belief.update(geometry.positions[node], geometry.rotations[node], geometry.directions, ranges,
                  np.arange(rays) % 2 == 0)


def warm_belief_kernels(geometry, belief_spec, ig: bool = True) -> None:
    """Compile (or load) here, once per process and kind of grid, the belief's kernels a
    policy process will call: a sandboxed process cannot write the compiled-kernel cache
    (it sees the package read-only), so without this every policy process of every run
    would compile them anew on a machine whose cache is cold. Synthetic measurements
    from two nodes, no world content. Without `ig`, the update's kernels only (the
    warm-up's other process compiles the information gain's meanwhile)."""
    key = (geometry.grid.shape[2] == 1, repr(belief_spec))
    if key in _WARMED:
        return
    from ..belief import belief_factory

    belief = belief_factory(belief_spec)(geometry)
    n = len(geometry.positions)
    for node in (0, min(1, n - 1)):
        _synthetic_scan(belief, geometry, node)
        if ig:
            belief.ig_nodes(np.arange(min(n, 4)))
    if ig:
        belief.ig(geometry.positions[:1], geometry.rotations[:1])
        _WARMED.add(key)


def warm_plugin_metrics(geometry, belief_spec, metric_sets) -> bool:
    """Compile here, once per process, kind of grid and set, the ray kernel of each set of
    plug-in metrics in `metric_sets` (names a policy of the run asks its belief for: the
    plug-ins among them, in their order, make one kernel, `belief.metrics.ray_kernel`),
    the plug-ins that register them imported. A kernel with a plug-in's
    call in it is made from generated source, so numba cannot keep it on disk: without
    this, every policy process would compile it anew (seconds) in every episode. Synthetic
    measurements from two nodes, no world content. Returns whether it compiled one."""
    from .. import registry
    from ..belief import belief_factory
    from ..belief.metrics import plugin_names

    known, compiled = set(registry.ids("metric")), False
    for names in metric_sets:
        extras = plugin_names([name for name in names if name in known])
        key = (geometry.grid.shape[2] == 1, repr(belief_spec), extras)
        if not extras or key in _WARMED:
            continue
        belief = belief_factory(belief_spec)(geometry)
        _synthetic_scan(belief, geometry, 0)
        belief.metric_values(np.arange(min(len(geometry.positions), 4)), extras)
        _WARMED.add(key)
        compiled = True
    return compiled


def needs_plugins(spec, metrics=None, suite_plugins: bool = True) -> bool:
    """Whether the policy `spec` runs plug-in code: a plug-in policy, one asking its belief
    for a plug-in metric (`metrics`, its `metric_sets` where already known), or, where the
    suite has plug-ins (`suite_plugins`), a built-in that loads code its parameters or its
    model name (`Policy.loads_code`, a learner)."""
    from .. import registry
    from ..contracts.learner import is_learner

    if registry.plugin_package("policy", spec.id) is not None or (metric_sets(spec) if metrics is None else metrics):
        return True
    cls = registry.resolve("policy", spec.id)
    return suite_plugins and (getattr(cls, "loads_code", False) is True or is_learner(cls))


def model_modules(spec) -> list[str]:
    """The modules the trained model of the policy `spec` names from its parameters, which
    its fork server imports (a learner's `model_modules`: a regressor other than its default)."""
    from .. import registry

    named = getattr(registry.resolve("policy", spec.id), "model_modules", None)
    return list(named(dict(spec.params))) if callable(named) else []


def metric_sets(spec) -> list[tuple]:
    """The sets of metric names the policy `spec` may ask its belief for that hold a plug-in
    metric, as far as its spec says: its id (a metric's heuristic has the metric's id) and a
    `metrics` parameter (a learner's feature columns)."""
    from .. import registry
    from ..belief.kernels import METRICS

    plugins = set(registry.ids("metric")) - set(METRICS)
    metrics = spec.params.get("metrics")
    sets = [(spec.id,)]
    if isinstance(metrics, (list, tuple)) and all(isinstance(name, str) for name in metrics):
        sets.append(tuple(metrics))
    return [names for names in sets if plugins.intersection(names)]


def prepared_node_rays(geometry, belief_spec) -> None:
    """Build here the pose graph's rays (`harness.belief.node_rays`) a policy process's
    belief walks, as the belief itself would (the sequences; the index where the belief
    would build one), so that every policy process forked for this world inherits them
    instead of building them anew in each episode. Rays depend on the poses, the sensor
    and the grid only, never on the world; only the current pose graph's are kept."""
    from ..belief import belief_factory, node_rays
    from ..belief.occupancy import INDEX_MIN_RAYS

    node_rays.set_shared_bytes(0)  # the current pose graph's, whatever its size; no other
    rays = belief_factory(belief_spec)(geometry).node_rays
    rays.sequences()
    if rays.n_rays >= INDEX_MIN_RAYS or geometry.grid.shape[2] == 1:
        rays.index()


def prepare_geometry(geometry, belief_spec, belief: bool) -> None:
    """Keep `geometry` here: the pose graph's that policy processes forked from now on
    play (they are not sent it); with `belief`, each process forked ahead of its episode
    builds a fresh belief of it while it waits (`build_ahead`)."""
    _PREPARED.clear()
    _PREPARED["geometry"] = geometry
    _PREPARED["spec"] = (belief_spec,) if belief else None


def build_ahead() -> None:
    """In a process forked ahead of its episode, while it waits: a fresh belief of the
    prepared geometry, for `fresh_belief` to hand out. Its pages are this process's own,
    written here, on a core the harness leaves idle while it plays the episode before."""
    spec = _PREPARED.get("spec")
    if spec is not None:
        from ..belief import belief_factory

        _PREPARED["belief"] = (repr(spec[0]), belief_factory(spec[0])(_PREPARED["geometry"]))


def prepared_geometry():
    """The geometry this process was forked with (`prepare_geometry`); an error if none."""
    if "geometry" not in _PREPARED:
        raise RuntimeError("sent no geometry, and none was prepared in this process")
    return _PREPARED["geometry"]


def fresh_belief(geometry, belief_spec):
    """A fresh belief of `geometry`: the one built ahead (`build_ahead`; taken once, never
    handed out twice) where it is of this geometry and belief spec, else a new one."""
    from ..belief import belief_factory

    built = _PREPARED.pop("belief", None)
    if built is not None and _PREPARED.get("geometry") is geometry and built[0] == repr(belief_spec):
        return built[1]
    return belief_factory(belief_spec)(geometry)
