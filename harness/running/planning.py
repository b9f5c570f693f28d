"""Planning a suite: which worlds each split holds, which learners to train, which
episodes to run. Every seed and id is derived by name from the root seed, never from the
order in which anything runs."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .. import registry
from ..config import ResolvedSuite, stable_hash
from ..candidates import is_tuned
from ..learner import is_learner
from ..seeding import derive_seed
from ..sensing.instance import instance_key
from .store import Store
from .training import model_key, model_path, stored_model_ok

EPISODE_VERSION = 1
SPLITS = ("train", "test")


@dataclass(frozen=True)
class InstanceSlot:
    """One world of one split of one dataset: where its instance comes from (seed) and
    where it is cached (key)."""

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


@dataclass(frozen=True)
class Training:
    """One learner to train on one dataset's train split (once; the model is stored).
    `dataset_index` is the dataset whose train split it learns from (for a dataset with
    `train_from`, the one it names)."""

    dataset_index: int
    policy_index: int
    key: str
    seed: int
    train_worlds: tuple


def worlds(resolved: ResolvedSuite, split: str) -> list[InstanceSlot]:
    """The worlds of `split` for every dataset, seeds derived by name from the root seed."""
    out = []
    root = resolved.suite.seed
    for d_index, dataset in enumerate(resolved.datasets):
        for index in range(getattr(dataset, split)):
            seed = derive_seed(root, "world", dataset.name, split, index)
            out.append(InstanceSlot(d_index, dataset.name, split, index, seed, instance_key(dataset, seed)))
    return out


def trainings(resolved: ResolvedSuite) -> dict[tuple[int, int], Training]:
    """(dataset index, policy index) -> Training, for every learner policy."""
    out = {}
    train_worlds = worlds(resolved, "train")
    for p_index, policy in enumerate(resolved.policies):
        if not (is_learner(registry.resolve("policy", policy.id)) or is_tuned(policy)):
            continue
        names = [d.name for d in resolved.datasets]
        for d_index, evaluated in enumerate(resolved.datasets):
            if not policy.runs_on(evaluated.name):
                continue
            # a dataset with train_from uses the model of the dataset it names (one model)
            source = names.index(evaluated.train_from) if evaluated.train_from else d_index
            dataset = resolved.datasets[source]
            mine = tuple(w for w in train_worlds if w.dataset_index == source)
            seed = derive_seed(resolved.suite.seed, "learner", dataset.name, policy.label)
            key = model_key(dataset, [w.key for w in mine], policy, resolved.suite.belief, seed)
            out[(d_index, p_index)] = Training(source, p_index, key, seed, mine)
    return out


def plan(resolved: ResolvedSuite) -> list[Unit]:
    """Every evaluation episode: dataset x test world x policy."""
    units = []
    root = resolved.suite.seed
    models = trainings(resolved)
    for world in worlds(resolved, "test"):
        dataset = resolved.datasets[world.dataset_index]
        for p_index, policy in enumerate(resolved.policies):
            if not policy.runs_on(world.dataset):
                continue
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


def _cached(cache_dir: Path, key: str) -> bool:
    return (Path(cache_dir) / key / "meta.json").exists()


def missing_worlds(units: list[Unit], cache_dir: Path) -> list[InstanceSlot]:
    """Distinct worlds the units need whose instance is not in the cache yet."""
    seen, out = set(), []
    for u in units:
        if u.instance_key in seen:
            continue
        seen.add(u.instance_key)
        if not _cached(cache_dir, u.instance_key):
            out.append(InstanceSlot(u.dataset_index, u.dataset, u.split, u.world_index, u.world_seed,
                                    u.instance_key))
    return out


def worlds_to_render(todo: list[Unit], resolved: ResolvedSuite, out_dir: Path, cache_dir: Path) -> list[InstanceSlot]:
    """Test worlds the units need, plus the train worlds of learners still to train, that
    are not in the cache yet."""
    missing = missing_worlds(todo, cache_dir)
    needed = {(u.dataset_index, u.policy_index) for u in todo}
    for key, training in trainings(resolved).items():
        if key in needed and not stored_model_ok(model_path(out_dir, training.key), quiet=True):
            missing += [w for w in training.train_worlds if w not in missing and not _cached(cache_dir, w.key)]
    return missing


def needs_model(resolved: ResolvedSuite, unit: Unit) -> bool:
    policy = resolved.policies[unit.policy_index]
    return is_learner(registry.resolve("policy", policy.id)) or is_tuned(policy)
