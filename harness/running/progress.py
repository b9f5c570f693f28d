"""Progress bars (rich) for rendering, training and episodes; silent when not a terminal
unless asked."""

from __future__ import annotations

import contextlib


class _Bar:
    def __init__(self, progress):
        self.progress = progress

    def task(self, description: str, total: int):
        if self.progress is None:
            return lambda advance=1: None
        task_id = self.progress.add_task(description, total=total)
        return lambda advance=1: self.progress.advance(task_id, advance)


@contextlib.contextmanager
def progress_bar(console=None):
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    if console is None:
        yield _Bar(None)
        return
    with Progress(TextColumn("{task.description:<18}"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), console=console, transient=False) as progress:
        yield _Bar(progress)
