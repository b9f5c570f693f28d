"""What the stages of one run share: the resolved suite, its plan, the executor, the store
and the run's folders, with the console it speaks on. One object travels through
rendering, training, the episodes and the report instead of their long argument lists."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class RunContext:
    """One run's shared state. `out_dir` is the suite's results folder (the store, the
    models and the report live there); `cache_dir` the instance cache; `console` the rich
    console the run prints its progress and its lines on (None: a quiet run). `plan`,
    `store` and `executor` are None where a stage does not need them (a report made from
    the store alone has no executor; training in a sandbox has no store and no test
    split)."""

    resolved: Any  # spec.config.ResolvedSuite
    out_dir: Path
    cache_dir: Path
    executor: Any = None  # an `executors.Executor`
    store: Any = None  # a `store.Store`
    plan: Any = None  # a `planning.Plan`
    console: Any = None

    def say(self, message: str) -> None:
        """Print one line to the user (nothing in a quiet run)."""
        if self.console is not None:
            self.console.print(message)
