"""infogather-bench: a benchmark harness for adaptive information gathering.

The public API is what this package names in `__all__`: plug-ins and scripts write
`from harness import WorldGenerator, Policy, register`. Those names stay when the modules
behind them move; everything else is internal and may change between versions. A name
is imported from its module the first time it is asked for, so `import harness` stays
cheap. The built-in worlds, heuristics, oracles and learners use these names only
(`tests/harness/test_public_api.py`).

Internals are grouped by concern (docs/design.md, "Layout"):

    contracts/     what a plug-in implements or receives: worlds, scenes, policies,
                   observations, learners, metrics, the problem, parameter models
    spec/          a suite as data: its schema, reading it, checks, memory estimates, measures
    containment/   running code the harness does not trust: sandbox, child, limits
    sensing/       a world -> per-node measurements and covered sets (instances)
    belief/        what a non-clairvoyant policy knows: occupancy, IG kernels, features
    running/       plan units, train learners, execute on an executor, store episodes
    reporting/     the store's rows -> tables, statistics, figures, manifest
    cli, pipeline, results, gym, checks, warmup   the entry points

`tests/harness/test_layout.py` enforces the direction and the absence of import cycles.
"""

import importlib as _importlib
import os as _os

# numba's TBB layer is too old on Debian's TBB and warns once Open3D has loaded TBB;
# workqueue is deterministic and needs nothing (set here once, before any kernel compiles).
# It is not safe to enter from several threads at once: a process calls the kernels from
# one thread (the Dask executor refuses workers with several task threads).
_os.environ.setdefault("NUMBA_THREADING_LAYER", "workqueue")

_PUBLIC = {
    # registering plug-ins
    "harness.registry": ("register", "load_entry_point", "registered=ids"),
    # worlds
    "harness.contracts.world": ("WorldGenerator", "Recording"),
    "harness.contracts.scene": ("Scene", "Body", "mesh_extents", "raw_mesh", "PYBULLET_DATA"),
    "harness.contracts.meshes": ("mesh_files", "MESH_SUFFIXES"),
    # policies and what they observe
    "harness.contracts.policy": ("Policy", "Observation", "Belief", "GraphView", "Measurement", "GroundTruth"),
    "harness.contracts.problem": ("Problem", "State"),
    # learners
    "harness.contracts.learner": ("Learner", "TrainSplit", "split_indices"),
    # information-gain metrics
    "harness.contracts.metric": ("Metric",),
    "harness.belief.kernels": ("METRICS",),
    "harness.belief.metrics": ("metric",),
    # parameters
    "harness.contracts.params": ("Params", "NoParams", "Range", "InputPath", "check_min_max", "added"),
    # seeds and errors
    "harness.seeding": ("derive_seed", "generator"),
    "harness.errors": ("HarnessError", "DataError", "FairnessError"),
    # coverage sets, for clairvoyant policies (covered bitsets of `GroundTruth`)
    "harness.sensing.voxels": ("marginal_gains", "popcount"),
    # a belief and the learners' features
    "harness.belief": ("belief_factory",),
    "harness.belief.features": ("FeatureSpec", "PAPER_FEATURES", "feature_matrix", "feature_names", "gym_observation",
                                "default_penalty", "shares", "heuristic_scores",
                                "FEATURE_SETS", "DEFAULT_CONSTRAINED_LAMBDA"),
    # playing episodes and rendering worlds (learners' roll-ins, belief-only references)
    "harness.episode": ("run_episode", "play_episode", "Episode"),
    "harness.sensing.instance": ("render_instance", "instance_key", "make_sensor"),
    "harness.sensing.posegraph": ("PoseGraph",),
    "harness.sensing.sensors": ("Sensor",),  # a sensor plug-in subclasses it
    "harness.sensing.tum": ("tum=",),  # reading recorded RGB-D sequences (TUM format): the module
    "harness.files": ("files_fingerprint",),
    # checks a plug-in author runs
    "harness.checks": ("check_world", "check_policy", "check_learner"),
    # running suites and reading results
    "harness.spec.suite": ("load_suite",),
    "harness.pipeline": ("run_suite=run",),
    "harness.results": ("load_results=load", "export_results=export", "aggregate_results=aggregate"),
}
# public name -> (module, its name there): "public=attr" where the module's name would be
# unclear here, "public=" for the module itself
_WHERE = {entry.split("=")[0]: (module, entry.split("=")[-1]) for module, names in _PUBLIC.items() for entry in names}
__all__ = sorted(_WHERE)


def __getattr__(name: str):
    if name not in _WHERE:
        raise AttributeError(f"module 'harness' has no attribute {name!r}")
    module, attr = _WHERE[name]
    value = _importlib.import_module(module)
    value = getattr(value, attr) if attr else value
    globals()[name] = value  # asked once
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
