"""Typed errors. Every error a user can cause is a `HarnessError`: the CLI prints its
one-line message and exits with code 2, without a traceback."""

from __future__ import annotations

import difflib


class HarnessError(Exception):
    """Base class of all errors caused by user input (exit code 2)."""

    exit_code = 2


MAX_ECHO = 200  # characters of a user's value an error message repeats


def shorten(value: object, limit: int = MAX_ECHO) -> str:
    """`repr(value)`, cut to `limit` characters (a hostile 50 MB name is not echoed whole)."""
    text = repr(value) if not isinstance(value, str) else repr(value[: limit + 1])
    return text if len(text) <= limit else text[: limit - 3] + "..."


class ConfigError(HarnessError):
    """A suite file (or parameter) is wrong: `where` names the place, `value` the value."""

    def __init__(self, where: str, message: str | None = None, value: object = None):
        self.where = where
        self.value = value
        text = where if message is None else f"{where}: {message}"
        if value is not None:
            text += f" (got {shorten(value)})"
        super().__init__(text)


class UnknownId(HarnessError):
    """A world, policy or sensor id that is not registered."""

    def __init__(self, kind: str, given: str, known: list[str], where: str | None = None):
        self.kind = kind
        self.given = given
        self.suggestions = closest(given[:MAX_ECHO], known)
        prefix = f"{where}: " if where else ""
        text = f"{prefix}unknown {kind} id {shorten(given)}"
        if self.suggestions:
            text += "; did you mean " + " or ".join(repr(s) for s in self.suggestions) + "?"
        else:
            text += "; known: " + ", ".join(sorted(known))
        super().__init__(text)


class PluginError(HarnessError):
    """A plug-in module or entry point that cannot be imported."""


class DataError(HarnessError):
    """An input file (a mesh, a recorded sequence) that cannot be used; the message names it."""


class StoreError(HarnessError):
    """A results store that cannot be used (other suite, other format, not writable)."""


class RunAborted(HarnessError):
    """The run could not go on (a worker process died under it): the finished episodes are
    stored; exit code 1, as for failed units."""

    exit_code = 1


class FairnessError(RuntimeError):
    """Internal guard: a non-clairvoyant component was about to see the true world or a
    training component the test split. This is a bug, not a user error."""


def closest(given: str, known: list[str], n: int = 3) -> list[str]:
    """The registered ids nearest to `given` (difflib ratio), best first."""
    return difflib.get_close_matches(given, sorted(known), n=n, cutoff=0.5)
