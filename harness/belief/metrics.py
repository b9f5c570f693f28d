"""Information-gain metrics by id: the built-in six (columns of the compiled kernel) and
plug-in metrics (`harness.contracts.metric.Metric`), which are compiled into a variant of the same
kernel so that all of them are summed in one walk over the rays.

`ray_kernel(extras)` is `ig_kernels.ig_rays` itself without plug-ins, and otherwise a
variant compiled (once per process and set of metrics) from `ig_rays`'s own source with
the plug-ins' per-voxel calls inserted at its `# metric hooks` lines: the built-in sums it
writes are the same operations in the same order, so the same numbers."""

from __future__ import annotations

import inspect
import textwrap

import numpy as np
from numba import prange

from .. import registry
from ..compiled import threaded
from ..errors import PluginError
from ..contracts.metric import Metric
from . import ig_kernels
from .ig_kernels import N_SUMS
from .kernels import METRICS, N_METRICS

AVERAGE_ENTROPY, OCCLUSION_AWARE, UNOBSERVED_VOXEL, UNOBSERVED_ENTROPY, REAR_SIDE_VOXEL, REAR_SIDE_ENTROPY = (
    Metric(column=i, reduce="mean" if name == "average_entropy" else "sum", description=name)
    for i, name in enumerate(METRICS))

_KERNELS: dict[tuple, object] = {}


def metric(name: str, where: str | None = None) -> Metric:
    """The registered metric `name` (one-line error if unknown or not a Metric)."""
    registry.check_known("metric", name, where)
    found = registry.resolve("metric", name, where)
    if not isinstance(found, Metric):
        raise PluginError(f"{where + ': ' if where else ''}metric {name!r} resolves to {type(found).__name__}, "
                          "not a harness.contracts.metric.Metric")
    return found


def plugin_names(names) -> tuple[str, ...]:
    """The names among `names` that are not built-in columns, in order, without repeats."""
    out = []
    for name in names:
        if name not in METRICS and name not in out:
            metric(name)
            out.append(name)
    return tuple(out)


def _hooked_source(n_extras: int) -> str:
    """`ig_rays`'s source with `n_extras` per-voxel calls at its hook lines."""
    source = textwrap.dedent(inspect.getsource(ig_kernels.ig_rays.py_func))
    lines = [line for line in source.splitlines() if not line.lstrip().startswith("@")]
    hooks = {
        "start": [f"x{e} = 0.0" for e in range(n_extras)],
        "voxel": [f"x{e} += m{e}(p, h, unknown, visibility, table, c, i, j, k, shape, occupied_above)"
                  for e in range(n_extras)],
        "store": [f"sums[r, {N_SUMS + e}] = x{e}" for e in range(n_extras)],
    }
    out = []
    for line in lines:
        stripped = line.strip()
        if stripped.startswith("# metric hooks: "):
            indent = line[: len(line) - len(line.lstrip())]
            out += [indent + code for code in hooks[stripped.removeprefix("# metric hooks: ")]]
        else:
            out.append(line)
    found = sum(line.strip().startswith("# metric hooks: ") for line in lines)
    if found != 3:
        raise RuntimeError(f"ig_rays has {found} metric hook lines, expected 3")
    return "\n".join(out).replace("def ig_rays(", "def ig_rays_with_plugins(", 1)


def ray_kernel(extras: tuple[str, ...] = ()):
    """The ray kernel summing the built-in six and the plug-in metrics `extras`."""
    if not extras:
        return ig_kernels.ig_rays
    if extras not in _KERNELS:
        namespace = dict(vars(ig_kernels))
        namespace.update({f"m{e}": metric(name).voxel for e, name in enumerate(extras)})
        exec(compile(_hooked_source(len(extras)), f"<ig_rays with {', '.join(extras)}>", "exec"), namespace)
        _KERNELS[extras] = threaded(nogil=True, error_model="numpy",
                                    fastmath=ig_kernels._FAST)(namespace["ig_rays_with_plugins"])
    return _KERNELS[extras]


def dilate(cells: np.ndarray, shape, reach: int) -> np.ndarray:
    """The linear indices of every voxel within `reach` (Chebyshev) of one of `cells`."""
    if not len(cells) or not reach:
        return cells
    shape = np.asarray(shape, np.int64)
    ijk = np.stack(np.unravel_index(cells, tuple(shape)), axis=1)
    span = np.arange(-reach, reach + 1)
    offsets = np.stack(np.meshgrid(span, span, span, indexing="ij"), axis=-1).reshape(-1, 3)
    near = np.clip((ijk[:, None, :] + offsets[None]).reshape(-1, 3), 0, shape - 1)
    return np.unique(np.ravel_multi_index(near.T, tuple(shape)))


@threaded(cache=True, nogil=True)
def reduce_extras(sums, views, n_dirs, means):
    """Per-view values (len(views), len(means)) of the plug-in metrics from the ray sums;
    `means[e]`: plug-in e is divided by the voxels read (column N_METRICS of the sums)."""
    out = np.zeros((views.shape[0], means.shape[0]))
    for q in prange(views.shape[0]):
        v = views[q]
        count = 0.0
        for r in range(v * n_dirs, (v + 1) * n_dirs):
            for e in range(means.shape[0]):
                out[q, e] += sums[r, N_SUMS + e]
            count += sums[r, N_METRICS]
        for e in range(means.shape[0]):
            if means[e]:
                out[q, e] = out[q, e] / count if count > 0 else 0.0
    return out
