"""Training in a sandbox (sealed runs, docs/isolation.md): the learners' `fit` and their
roll-ins run in one bubblewrap sandbox with a process pool of its own, handed the suite
(no key in it), the trainings (train worlds only) and nothing else. It sees the system,
the installed packages, the suite's plug-in modules, the cached instances of its train
worlds (read-only) and an empty folder for what it trains; not the results
folder, the store, the key's file, any test instance or the harness's processes; it
stores models in a folder of its own, which the harness moves into `models/`. What a
learner finds there by searching its memory, its processes or the disk holds no test
seed to rebuild a test world from."""

from __future__ import annotations

import contextlib
import os
import shutil
import sys
import tempfile
from pathlib import Path

from .. import registry
from ..containment.bwrap import NOBODY
from ..containment.child import Server
from ..containment.sandbox import STARTUP_SECONDS, Child, ChildError
from .tasks import TaskFailure
from .training import model_path, stored_model_ok, training_name

SERVER = "harness.running.contained_training:TrainingServer"


def train_contained(needed: set, resolved, trainings: dict, out_dir: Path, cache_dir: Path, say=print,
                    workers: int = 1, seconds: dict | None = None):
    """`training.train` in a sandbox: every learner the keys `needed` name that is not
    stored yet is trained there. Returns ({slot: model path}, failures)."""
    models, todo = {}, {}
    for key, training in sorted(trainings.items()):
        if key not in needed:
            continue
        path = model_path(out_dir, training.key)
        if stored_model_ok(path):
            models[key] = str(path)
        else:
            todo[key] = training
    if not todo:
        return models, []
    shown = sorted({str(Path(cache_dir) / w.key) for training in todo.values() for w in training.train_worlds})
    say(f"training {len(todo)} model(s) in a sandbox that holds no test world (sealed run)")
    with _outbox(Path(out_dir)) as outbox:
        child = Child(resolved.suite.plugins, registry.plugin_dirs(), shown, sandbox=True, writable=[outbox],
                      label="training (sealed)")
        try:
            child.call(SERVER, STARTUP_SECONDS, "start training")
            child.call(("plugins", list(resolved.suite.plugins)), STARTUP_SECONDS, "import the plug-ins for training")
            reply = child.call(("train", resolved, todo, str(outbox), str(cache_dir), int(workers)), None, "train")
        except ChildError as exc:
            child.kill()
            names = ", ".join(training_name(resolved, t) for t in todo.values())
            return models, [TaskFailure(f"training {names}", f"the training sandbox failed: {exc}", exc.detail)]
        finally:
            child.close()
        for d_index, p_index, replicate, _ in reply["models"]:
            slot = (d_index, p_index, replicate)
            key = trainings[slot].key
            stored = model_path(out_dir, key)
            stored.parent.mkdir(parents=True, exist_ok=True)
            for suffix in (".joblib", ".json"):  # the history last: a model without one is not complete
                os.replace(model_path(outbox, key).with_suffix(suffix), stored.with_suffix(suffix))
            models[slot] = str(stored)
    if seconds is not None:
        seconds.update(reply["seconds"])
    return models, [TaskFailure(*failure) for failure in reply["failures"]]


@contextlib.contextmanager
def _outbox(out_dir: Path):
    """A folder the sandbox stores its models in (its own user's, where that is not ours),
    moved into the results folder's models by the harness, then removed."""
    out_dir.mkdir(parents=True, exist_ok=True)
    outbox = Path(tempfile.mkdtemp(prefix=".training-", dir=out_dir))
    try:
        (outbox / "models").mkdir()
        if os.geteuid() == 0:
            for folder in (outbox, outbox / "models"):
                os.chown(folder, NOBODY, NOBODY)
        yield outbox
    finally:
        shutil.rmtree(outbox, ignore_errors=True)


class _StderrLines:
    """A console for the sandbox's lines: each on stderr, as it is (the parent relays them)."""

    @staticmethod
    def print(message: str) -> None:
        print(message, file=sys.stderr, flush=True)


class TrainingServer(Server):
    """The sandbox's side. Requests: ("plugins", modules), then ("train", resolved suite,
    trainings, results folder, instance cache, workers) -> {"models": [[dataset index,
    policy index, replicate, path]], "failures": [[unit, error, detail]], "seconds": {name: s}}."""

    def on_plugins(self, modules):
        registry.import_plugins(modules)

    @staticmethod
    def on_train(resolved, trainings: dict, out_dir: str, cache_dir: str, workers: int) -> dict:
        from .context import RunContext
        from .executors import LocalExecutor
        from .training import train

        seconds: dict = {}
        with LocalExecutor(workers, list(resolved.suite.plugins)) as executor:
            run = RunContext(resolved, Path(out_dir), Path(cache_dir), executor, console=_StderrLines())
            models, failures = train(set(trainings), run, trainings, frozenset(), seconds)
        return {"models": [[*slot, path] for slot, path in sorted(models.items())],
                "failures": [[f.unit, f.error, f.detail] for f in failures], "seconds": seconds}
