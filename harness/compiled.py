"""Kernels with a parallel loop, compiled in two variants: `threaded(...)` in place of
`njit(parallel=True, ...)` gives a kernel that runs numba's parallel version where the
calling thread's kernel budget (`numba.get_num_threads()`) has more than one thread, and
the same source compiled without `parallel` (its `prange` a plain `range`) where it has
one. Every such kernel of ours writes each iteration's results apart (or counts, or only
sets flags), so the two give the same results, bit for bit.

Why: numba's parallel lowering costs 2-5 times the compile time of the same loop serial
(the belief's and the information gain's kernels: about 24 s of one core against 9 s),
and a run on every core (the default: one worker per core) gives each worker's kernels
one thread, where the parallel version has nothing to split. A run compiles, and the
warm-up caches, only the variant it uses (`variant(threads)`).

Each variant has its own entry in numba's on-disk cache: the serial one is compiled from
a copy of the function named `<name>__serial` (numba names a cache file by the function's
qualified name and keys it by its bytecode, not by its options)."""

from __future__ import annotations

import functools
import types

import numba
from numba import njit

SERIAL_SUFFIX = "__serial"


def variant(threads: int) -> str:
    """The variant a kernel budget of `threads` threads runs: "parallel" or "serial"."""
    return "parallel" if threads > 1 else "serial"


class ThreadedKernel:
    """A kernel in its `parallel` and `serial` numba dispatchers; calling it calls the
    one of the calling thread's budget."""

    def __init__(self, py_func, options: dict):
        self.py_func = py_func
        self.parallel = njit(parallel=True, **options)(py_func)
        self.serial = njit(**options)(_renamed(py_func, py_func.__name__ + SERIAL_SUFFIX))
        functools.update_wrapper(self, py_func)

    def dispatcher(self, threads: int | None = None):
        """The dispatcher for a budget of `threads` (default: the calling thread's)."""
        if threads is None:
            threads = numba.get_num_threads()
        return self.parallel if threads > 1 else self.serial

    def __call__(self, *args):
        return self.dispatcher()(*args)

    def __repr__(self) -> str:
        return f"<threaded kernel {self.py_func.__module__}.{self.py_func.__qualname__}>"


def threaded(**options):
    """Decorator: `njit(parallel=True, **options)` as a `ThreadedKernel`."""
    options.pop("parallel", None)

    def wrap(py_func) -> ThreadedKernel:
        return ThreadedKernel(py_func, options)

    return wrap


def _renamed(py_func, name: str):
    """A copy of `py_func` under another name (the same code, globals and defaults)."""
    copy = types.FunctionType(py_func.__code__, py_func.__globals__, name, py_func.__defaults__,
                              py_func.__closure__)
    copy.__qualname__ = py_func.__qualname__[: -len(py_func.__name__)] + name
    copy.__module__ = py_func.__module__
    copy.__doc__ = py_func.__doc__
    copy.__kwdefaults__ = py_func.__kwdefaults__
    return copy
