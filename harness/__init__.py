"""infogather-bench: a benchmark harness for adaptive information gathering.

The public plug-in API (stable; the docs' examples and plug-ins import from these):

    harness.registry   register(kind, id, "module:attr", description)
    harness.contracts.world      WorldGenerator
    harness.contracts.scene      Scene, Body
    harness.contracts.policy     Policy, Observation, GraphView, Measurement, GroundTruth
    harness.contracts.learner    Learner (the learner contract), TrainSplit
    harness.checks     check_world

Everything else is internal and may move. Internals are grouped by the stage of the
pipeline that data flows through; each stage imports only the core and earlier stages:

    core (this folder)  errors, seeding, registry, config, suite, files, scene, world,
                        policy, problem, episode, learner
    sensing/            a world -> per-node measurements and covered sets (instances)
    belief/             what a non-clairvoyant policy knows: occupancy, IG kernels, features
    running/            plan units, train learners, execute on an executor, store episodes
    reporting/          the store's rows -> tables, statistics, figures, manifest
    pipeline, checks, cli   the entry points that tie the stages together

`tests/harness/test_layout.py` enforces the direction and the absence of import cycles.
"""

import os as _os

# numba's TBB layer is too old on Debian's TBB and warns once Open3D has loaded TBB;
# workqueue is deterministic and needs nothing (set here once, before any kernel compiles).
# It is not safe to enter from several threads at once: a process calls the kernels from
# one thread (the Dask executor refuses workers with several task threads).
_os.environ.setdefault("NUMBA_THREADING_LAYER", "workqueue")
