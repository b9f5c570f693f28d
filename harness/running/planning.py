"""Planning a suite: which worlds each split holds, which learners to train, which
episodes to run, built once per run as a `Plan` that the runner, training and the report
all read. Every seed and id is derived by name from the root seed, never from the order in
which anything runs. Planning reads no disk state: what is stored or cached already is
the runner's question."""

from __future__ import annotations

from dataclasses import dataclass

from .. import registry
from ..spec.config import ResolvedSuite, stable_hash
from ..spec.candidates import is_trained
from ..seeding import derive_seed
from ..sensing.instance import instance_key

EPISODE_VERSION = 1
# the version of the learners' training: bump it when a change makes a stored model stale
# (a default of the learners' options, what a roll-in or a label means)
LEARNER_VERSION = 1
SPLITS = ("train", "test")


@dataclass(frozen=True)
class PlannedWorld:
    """One world of one split of one dataset as the plan names it: the seed its instance is
    rendered from and the key it is cached under (docs/design.md, "Terms")."""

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
    replicate: int = 0  # which of a trained policy's models plays it (0 for an untrained policy)

    @property
    def slot(self) -> tuple[int, int, int]:
        """(dataset index, policy index, replicate): the key of the model it plays, if any."""
        return self.dataset_index, self.policy_index, self.replicate


@dataclass(frozen=True)
class Training:
    """One model of a learner (replicate `replicate` of its `seeds`) to train on one
    dataset's train split (once; the model is stored). `dataset_index` is the dataset whose
    train split it learns from (for a dataset with `train_from`, the one it names)."""

    dataset_index: int
    policy_index: int
    key: str
    seed: int
    train_worlds: tuple
    replicate: int = 0


@dataclass(frozen=True)
class Plan:
    """Everything a run is made of, computed once: the episodes (`units`), the models to
    train (`trainings`, keyed by (dataset index, policy index, replicate): `Unit.slot`) and
    the worlds of each split."""

    units: tuple
    trainings: dict
    train_worlds: tuple
    test_worlds: tuple
    sealed_with: str | None = None  # a sealed run's key's SHA-256 (never the key)

    @property
    def test_keys(self) -> frozenset:
        return frozenset(w.key for w in self.test_worlds)


def model_key(dataset, train_keys: list[str], policy_spec, belief_spec, seed: int) -> str:
    """The hash a trained model is stored under: everything that produced it."""
    key = {"dataset": dataset.instance_spec(), "problem": dataset.problem.model_dump(mode="json"),
           "train": sorted(train_keys), "policy": policy_spec.model_dump(mode="json", exclude={"seeds"}),
           "belief": belief_spec.model_dump(mode="json") if belief_spec else None,
           "seed": seed, "version": LEARNER_VERSION}
    code = registry.code_hash("policy", policy_spec.id)
    if code is not None:  # a learner plug-in's source: an edit trains it again
        key["code"] = code
    return stable_hash(key)


def worlds(resolved: ResolvedSuite, split: str, seal=None) -> list[PlannedWorld]:
    """The worlds of `split` for every dataset, seeds derived by name from the root seed
    (test worlds under a `seal`: from the root seed and its secret key, `harness.running.sealing`)."""
    out = []
    root = resolved.suite.seed
    for d_index, dataset in enumerate(resolved.datasets):
        for index in range(getattr(dataset, split)):
            if split == "test" and seal is not None:
                seed = seal.world_seed(root, dataset.name, index)
            else:
                seed = derive_seed(root, "world", dataset.name, split, index)
            out.append(PlannedWorld(d_index, dataset.name, split, index, seed, instance_key(dataset, seed)))
    return out


def training_seed(resolved: ResolvedSuite, dataset: str, policy, replicate: int) -> int:
    """The seed replicate `replicate` of a trained `policy` is trained with on `dataset`'s
    train split: derived by name from the root seed (replicate 0 as before replicates
    existed), or, where the suite gives the policy a `random_state`, that value plus the
    replicate."""
    given = policy.params.get("random_state")
    if given is not None:
        return int(given) + replicate
    if replicate == 0:
        return derive_seed(resolved.suite.seed, "learner", dataset, policy.label)
    return derive_seed(resolved.suite.seed, "learner", dataset, policy.label, "replicate", replicate)


def trainings(resolved: ResolvedSuite, train_worlds: list | None = None) -> dict[tuple[int, int, int], Training]:
    """(dataset index, policy index, replicate) -> Training, for every replicate of every
    trained policy."""
    out = {}
    train_worlds = worlds(resolved, "train") if train_worlds is None else train_worlds
    for p_index, policy in enumerate(resolved.policies):
        if not is_trained(policy):
            continue
        names = [d.name for d in resolved.datasets]
        for d_index, evaluated in enumerate(resolved.datasets):
            if not policy.runs_on(evaluated.name):
                continue
            # a dataset with train_from uses the model of the dataset it names (one model)
            source = names.index(evaluated.train_from) if evaluated.train_from else d_index
            dataset = resolved.datasets[source]
            mine = tuple(w for w in train_worlds if w.dataset_index == source)
            for replicate in range(policy.seeds):
                seed = training_seed(resolved, dataset.name, policy, replicate)
                key = model_key(dataset, [w.key for w in mine], policy, resolved.suite.belief, seed)
                out[(d_index, p_index, replicate)] = Training(source, p_index, key, seed, mine, replicate)
    return out


def make_plan(resolved: ResolvedSuite, seal=None) -> Plan:
    """The run's plan: every evaluation episode (dataset x test world x policy), every
    learner to train, every world (the test worlds sealed by `seal`, if given)."""
    if resolved.suite.sealed and seal is None:
        raise ValueError("a sealed suite's plan needs its seal")
    train_worlds, test_worlds = worlds(resolved, "train"), worlds(resolved, "test", seal)
    models = trainings(resolved, train_worlds)
    return Plan(tuple(_units(resolved, test_worlds, models)), models, tuple(train_worlds), tuple(test_worlds),
                seal.digest if seal is not None else None)


def plan(resolved: ResolvedSuite, seal=None) -> list[Unit]:
    """Every evaluation episode: dataset x test world x policy (`make_plan(...).units`)."""
    return list(make_plan(resolved, seal).units)


def _units(resolved: ResolvedSuite, test_worlds: list, models: dict) -> list[Unit]:
    units = []
    root = resolved.suite.seed
    for world in test_worlds:
        dataset = resolved.dataset_of(world)
        for p_index, policy in enumerate(resolved.policies):
            if not policy.runs_on(world.dataset):
                continue
            policy_hash = stable_hash({"id": policy.id, "params": policy.params})
            episode_seed = derive_seed(root, "episode", world.dataset, world.split, world.index, policy_hash)
            code = registry.code_hash("policy", policy.id)
            for replicate in range(policy.seeds):  # every replicate plays the same worlds, same episode seeds
                training = models.get((world.dataset_index, p_index, replicate))
                what = {"instance": world.key, "problem": dataset.problem.model_dump(mode="json"),
                        "policy": policy_hash, "seed": episode_seed, "version": EPISODE_VERSION,
                        "belief": resolved.suite.belief.model_dump(mode="json"),
                        "model": training.key if training else None}
                if code is not None:  # a policy plug-in's source: an edit plays its episodes again
                    what["code"] = code
                units.append(Unit(stable_hash(what, length=20), world.dataset_index, world.dataset, world.split,
                                  world.index, world.seed, world.key, p_index, policy.label, episode_seed, replicate))
    return units


def needs_model(resolved: ResolvedSuite, unit: Unit) -> bool:
    """Whether the unit's policy plays with a trained model (`is_trained`)."""
    return is_trained(resolved.policy_of(unit))
