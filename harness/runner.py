"""`run`: a short pipeline of named steps — plan, skip_done, render, execute (each
finished episode stored at once), report."""

from __future__ import annotations

import json
import platform
import subprocess
from dataclasses import asdict, dataclass, field
from importlib import metadata
from pathlib import Path

from .config import ResolvedSuite, stable_hash
from .errors import FairnessError
from .instance import CACHE_VERSION, instance_key
from .report import write_report
from .seeding import derive_seed
from .store import Store, check_writable
from .tasks import TaskFailure, episode_task, render_task

EPISODE_VERSION = 1
SPLITS = ("train", "test")


@dataclass(frozen=True)
class World:
    """One world of one split of one dataset."""

    dataset_index: int
    dataset: str
    split: str
    index: int
    seed: int
    key: str


@dataclass(frozen=True)
class Unit:
    """One episode: a policy on a test world."""

    unit_id: str
    dataset_index: int
    dataset: str
    split: str
    world_index: int
    world_seed: int
    instance_key: str
    policy_index: int
    policy: str
    episode_seed: int


@dataclass
class RunOutcome:
    planned: int = 0
    skipped: int = 0
    stored: int = 0
    rendered: int = 0
    failures: list = field(default_factory=list)
    records: list = field(default_factory=list)


def worlds(resolved: ResolvedSuite, split: str) -> list[World]:
    """The worlds of `split` for every dataset, seeds derived by name from the root seed."""
    out = []
    root = resolved.suite.seed
    for d_index, dataset in enumerate(resolved.datasets):
        for index in range(getattr(dataset, split)):
            seed = derive_seed(root, "world", dataset.name, split, index)
            out.append(World(d_index, dataset.name, split, index, seed, instance_key(dataset, seed)))
    return out


@dataclass(frozen=True)
class Training:
    """One learner to train on one dataset's train split (once; the model is stored)."""

    dataset_index: int
    policy_index: int
    key: str
    seed: int
    train_worlds: tuple


def trainings(resolved: ResolvedSuite) -> dict[tuple[int, int], Training]:
    """(dataset index, policy index) -> Training, for every learner policy."""
    from . import registry
    from .learning import is_learner, model_key

    out = {}
    train_worlds = worlds(resolved, "train")
    for p_index, policy in enumerate(resolved.policies):
        if not is_learner(registry.resolve("policy", policy.id)):
            continue
        for d_index, dataset in enumerate(resolved.datasets):
            mine = tuple(w for w in train_worlds if w.dataset_index == d_index)
            seed = derive_seed(resolved.suite.seed, "learner", dataset.name, policy.label)
            key = model_key(dataset, [w.key for w in mine], policy, resolved.suite.belief, seed)
            out[(d_index, p_index)] = Training(d_index, p_index, key, seed, mine)
    return out


def plan(resolved: ResolvedSuite) -> list[Unit]:
    """Every evaluation episode: dataset x test world x policy."""
    units = []
    root = resolved.suite.seed
    models = trainings(resolved)
    for world in worlds(resolved, "test"):
        dataset = resolved.datasets[world.dataset_index]
        for p_index, policy in enumerate(resolved.policies):
            policy_hash = stable_hash({"id": policy.id, "params": policy.params})
            episode_seed = derive_seed(root, "episode", world.dataset, world.split, world.index, policy_hash)
            training = models.get((world.dataset_index, p_index))
            unit_id = stable_hash({"instance": world.key, "problem": dataset.problem.model_dump(mode="json"),
                                   "policy": policy_hash, "seed": episode_seed, "version": EPISODE_VERSION,
                                   "belief": resolved.suite.belief.model_dump(mode="json"),
                                   "model": training.key if training else None}, length=20)
            units.append(Unit(unit_id, world.dataset_index, world.dataset, world.split, world.index, world.seed,
                              world.key, p_index, policy.label, episode_seed))
    return units


def skip_done(units: list[Unit], store: Store) -> list[Unit]:
    done = store.done_ids()
    return [u for u in units if u.unit_id not in done]


def missing_worlds(units: list[Unit], cache_dir: Path) -> list[World]:
    """Distinct worlds the units need whose instance is not in the cache yet."""
    seen, out = set(), []
    for u in units:
        if u.instance_key in seen:
            continue
        seen.add(u.instance_key)
        if not (Path(cache_dir) / u.instance_key / "meta.json").exists():
            out.append(World(u.dataset_index, u.dataset, u.split, u.world_index, u.world_seed, u.instance_key))
    return out


def world_unit_id(world: World) -> str:
    return f"world {world.dataset}/{world.split}/{world.index} (seed {world.seed})"


def render(missing: list[World], resolved: ResolvedSuite, executor, cache_dir: Path, progress=None):
    """Render missing instances into the cache; returns {instance key: failure}."""
    failures = {}
    args = [(w.key, resolved.datasets[w.dataset_index], w.seed, str(cache_dir)) for w in missing]
    names = {w.key: world_unit_id(w) for w in missing}
    for result in executor.run(render_task, args):
        if isinstance(result, TaskFailure):
            failures[result.unit_id] = TaskFailure(names[result.unit_id], result.error, result.detail)
        if progress:
            progress()
    return failures


def execute(units: list[Unit], resolved: ResolvedSuite, executor, store: Store, cache_dir: Path,
            progress=None, broken_worlds=frozenset(), models: dict | None = None):
    """Run the units, storing each finished episode at once; returns the failures.
    `models` maps (dataset index, policy index) to a trained model's path."""
    failures = []
    models = models or {}
    belief = resolved.suite.belief
    runnable = [u for u in units if u.instance_key not in broken_worlds
                and ((u.dataset_index, u.policy_index) in models or not _needs_model(resolved, u))]
    args = [(u, resolved.datasets[u.dataset_index], resolved.policies[u.policy_index], str(cache_dir), belief,
             models.get((u.dataset_index, u.policy_index)))
            for u in sorted(runnable, key=lambda u: (u.instance_key, u.policy_index))]
    for result in executor.run(episode_task, args):
        if isinstance(result, TaskFailure):
            failures.append(result)
        else:
            store.put(result)
        if progress:
            progress()
    return failures


def _needs_model(resolved: ResolvedSuite, unit: Unit) -> bool:
    from . import registry
    from .learning import is_learner

    return is_learner(registry.resolve("policy", resolved.policies[unit.policy_index].id))


def train(todo: list[Unit], resolved: ResolvedSuite, out_dir: Path, cache_dir: Path, say=print, executor=None):
    """Train every learner the units need (once per dataset and configuration; stored
    models are reused), its roll-ins on the executor's workers when there are several.
    Returns ({(dataset, policy): model path}, failures)."""
    from . import registry
    from .learning import TrainSplit, WorldRef, save_model

    distribute = executor is not None and getattr(executor, "workers", 1) > 1
    run_map = (lambda fn, args: list(executor.run(fn, args))) if distribute else None
    from .tasks import cached_instance

    needed = {(u.dataset_index, u.policy_index) for u in todo}
    models, failures = {}, []
    test_keys = {w.key for w in worlds(resolved, "test")}
    for (d_index, p_index), training in sorted(trainings(resolved).items()):
        if (d_index, p_index) not in needed:
            continue
        path = Path(out_dir) / "models" / f"{training.key}.joblib"
        if path.exists():
            models[(d_index, p_index)] = str(path)
            continue
        dataset, spec = resolved.datasets[d_index], resolved.policies[p_index]
        name = f"{spec.label}@{dataset.name}"
        try:
            split = TrainSplit(tuple(cached_instance(dataset, w.seed, w.key, cache_dir) for w in training.train_worlds),
                               frozenset(test_keys),
                               refs=tuple(WorldRef(dataset, w.seed, w.key, str(cache_dir)) for w in training.train_worlds),
                               map=run_map)
            learner = registry.resolve("policy", spec.id)(**{**spec.params, "random_state": training.seed})
            say(f"training {name} on {len(split)} train worlds")
            learner.fit(split, dataset.problem, belief_spec=resolved.suite.belief,
                        progress=lambda message: say(f"  {name}: {message}"))
            save_model(learner, path)
            models[(d_index, p_index)] = str(path)
        except Exception as exc:
            import traceback

            if isinstance(exc, FairnessError):
                raise
            failures.append(TaskFailure(name, f"{type(exc).__name__}: {exc}", traceback.format_exc()))
    return models, failures


def manifest(resolved: ResolvedSuite, units: list[Unit]) -> dict:
    packages = {}
    for name in ("numpy", "scipy", "pybullet", "trimesh", "numba", "scikit-learn", "pandas", "matplotlib",
                 "pydantic", "PyYAML", "open3d", "infogather-bench"):
        try:
            packages[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            packages[name] = None
    return {
        "suite": resolved.suite.name,
        "root_seed": resolved.suite.seed,
        "config": resolved.to_json(),
        "versions": {"python": platform.python_version(), "cache_format": CACHE_VERSION,
                     "episode_format": EPISODE_VERSION, **packages},
        "git_revision": git_revision(),
        "units": [asdict(u) for u in units],
    }


def git_revision() -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).resolve().parent)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def report(resolved: ResolvedSuite, units: list[Unit], store: Store, out_dir: Path,
           cache_dir: Path | None = None) -> list[dict]:
    rows = store.rows({u.unit_id for u in units})
    spec = resolved.suite.report
    store.set_meta("resolved_suite", json.dumps(resolved.to_json(), sort_keys=True))
    records = write_report(out_dir, rows, [d.name for d in resolved.datasets], [p.label for p in resolved.policies],
                           manifest(resolved, units), spec.confidence, spec.ci, resolved.suite.seed)
    write_snapshots(resolved, units, rows, out_dir, cache_dir or Path(out_dir).parent / ".cache" / "instances")
    return records


def write_snapshots(resolved: ResolvedSuite, units: list[Unit], rows: list[dict], out_dir: Path,
                    cache_dir: Path) -> None:
    """`snapshots_<dataset>.png`: every policy on the dataset's first test world."""
    from .instance import build_instance
    from .report import save_figure
    from .snapshots import snapshot_figure, snapshot_steps

    if resolved.suite.report.snapshots == []:
        return
    import matplotlib.pyplot as plt

    by_unit = {r["unit_id"]: r for r in rows}
    for d_index, dataset in enumerate(resolved.datasets):
        first = [u for u in units if u.dataset_index == d_index and u.world_index == 0 and u.unit_id in by_unit]
        if not first:
            continue
        runs = {u.policy: by_unit[u.unit_id]["nodes"] for u in sorted(first, key=lambda u: u.policy_index)}
        instance = build_instance(dataset, first[0].world_seed, cache_dir)
        steps = snapshot_steps(resolved.suite.report.snapshots, dataset.problem.T)
        fig = snapshot_figure(instance, runs, steps, resolved.suite.belief,
                              f"{dataset.name}: test world 0 (seed {first[0].world_seed})")
        save_figure(fig, Path(out_dir) / f"snapshots_{dataset.name}.png")
        plt.close(fig)


def worlds_to_render(todo: list[Unit], resolved: ResolvedSuite, out_dir: Path, cache_dir: Path) -> list[World]:
    """Test worlds the units need, plus the train worlds of learners still to train, that
    are not in the cache yet."""
    missing = missing_worlds(todo, cache_dir)
    needed = {(u.dataset_index, u.policy_index) for u in todo}
    for key, training in trainings(resolved).items():
        if key in needed and not (out_dir / "models" / f"{training.key}.joblib").exists():
            missing += [w for w in training.train_worlds
                        if w not in missing and not (cache_dir / w.key / "meta.json").exists()]
    return missing


def run_units(todo: list[Unit], resolved: ResolvedSuite, executor, store: Store, out_dir: Path, cache_dir: Path,
              outcome: RunOutcome, console=None) -> None:
    """Render what is missing, train what is untrained, run the episodes (each stored)."""
    from .progress import progress_bar

    say = console.print if console is not None else (lambda message: None)
    stored_before = store.count()
    with progress_bar(console) as bar:
        missing = worlds_to_render(todo, resolved, out_dir, cache_dir)
        broken = {}
        if missing:
            broken = render(missing, resolved, executor, cache_dir, bar.task("rendering worlds", len(missing)))
            outcome.rendered = len(missing) - len(broken)
            outcome.failures += list(broken.values())
        models, train_failures = train(todo, resolved, out_dir, cache_dir, say, executor)
        outcome.failures += train_failures
        outcome.failures += execute(todo, resolved, executor, store, cache_dir, bar.task("episodes", len(todo)),
                                    frozenset(broken), models)
    outcome.stored = store.count() - stored_before


def run(resolved: ResolvedSuite, results_root: Path, cache_dir: Path | None = None, workers: int | None = None,
        console=None) -> RunOutcome:
    """Plan, skip what is stored, render / train / execute the rest, report."""
    from .executors import make_executor

    results_root = Path(results_root)
    out_dir = results_root / resolved.suite.name
    cache_dir = Path(cache_dir) if cache_dir else results_root / ".cache" / "instances"
    check_writable(results_root)
    check_writable(cache_dir)
    # the executor first: an unreachable cluster is refused before anything is written
    with make_executor(resolved.suite.executor, workers, resolved.suite.plugins) as executor:
        store = Store(out_dir, resolved.suite.name)
        try:
            units = plan(resolved)
            todo = skip_done(units, store)
            outcome = RunOutcome(planned=len(units), skipped=len(units) - len(todo))
            if todo:
                run_units(todo, resolved, executor, store, out_dir, cache_dir, outcome, console)
            outcome.records = report(resolved, units, store, out_dir, cache_dir)
        finally:
            store.close()
    return outcome
