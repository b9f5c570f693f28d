"""An `Instance`: one world rendered from every node of its pose graph, once. Per node
it holds the ray ranges and hit kinds (what a belief update needs) and the bitset of
covered target surface voxels `C_v` (what rewards need). Instances are cached on disk
under a hash of everything that determines them."""

from __future__ import annotations

import json
import sys
import zlib
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from . import posegraph as pg
from .. import registry
from ..spec.config import ResolvedDataset, stable_hash
from ..errors import PluginError, StoreError, shorten
from ..contracts.scene import DegenerateWorld, Scene, check_scene
from ..files import atomic_path
from ..seeding import derive_seed, generator
from .voxels import Grid, hit_points_inset, pack_bits, popcount, surface_voxels

CACHE_VERSION = 2
POSE_CLEARANCE = 0.1  # metres: uniform poses keep this far from every body
HIT_NONE, HIT_CLUTTER, HIT_TARGET = -1, 0, 1
_ARRAYS = ("positions", "rotations", "directions", "ranges", "hit_kind", "surface", "covered")


@dataclass
class Instance:
    key: str
    world: str
    seed: int
    dimension: int
    scene_json: dict
    scene_fingerprint: str
    positions: np.ndarray    # (n, 3) metres
    rotations: np.ndarray    # (n, 3, 3) camera-to-world
    start: int
    directions: np.ndarray   # (R, 3) unit ray directions in the sensor frame
    max_range: float
    image_shape: tuple
    ranges: np.ndarray       # (n, R) float32 metres; max_range where nothing was hit
    hit_kind: np.ndarray     # (n, R) int8: -1 nothing, 0 clutter, 1 target
    grid: Grid
    surface: np.ndarray      # (S,) sorted linear indices of target surface voxels
    covered: np.ndarray      # (n, words) uint64 bitsets over `surface`
    target_hit_in_surface: float  # share of target hits inside the grid that fall into a surface voxel

    @property
    def n_nodes(self) -> int:
        return len(self.positions)

    @property
    def n_surface(self) -> int:
        return len(self.surface)

    @property
    def visible_count(self) -> int:
        """|U_v C_v|: the surface voxels any node sees, the reward normaliser F(V, phi)."""
        union = np.bitwise_or.reduce(self.covered, axis=0)
        return int(popcount(union))

    @cached_property
    def distances(self) -> np.ndarray:
        """(n, n) distances between the nodes, computed once per instance (read-only)."""
        distances = self.pose_graph().distances
        distances.setflags(write=False)
        return distances

    def pose_graph(self) -> pg.PoseGraph:
        return pg.PoseGraph(self.positions, self.rotations, self.start)

    def hit_points(self, node: int) -> np.ndarray:
        """World points (R, 3) at the end of each of `node`'s rays (max range if no hit)."""
        world_dirs = self.directions @ self.rotations[node].T
        return self.positions[node] + world_dirs * self.ranges[node][:, None]

    def scene(self):
        from ..contracts.scene import Body, Scene

        data = self.scene_json
        bodies = tuple(Body(**{k: tuple(v) if isinstance(v, list) else v for k, v in b.items()})
                       for b in data["bodies"])
        return Scene(bodies, tuple(data["workspace_lo"]), tuple(data["workspace_hi"]),
                     data["dimension"], data["plane_height"])


def instance_key(dataset: ResolvedDataset, seed: int) -> str:
    """The cache key of (dataset, seed): its spec, the seed, the cache format and the source
    of the plug-ins that make it (a world or sensor plug-in's, `registry.code_hash`)."""
    key = {"spec": dataset.instance_spec(), "seed": int(seed), "version": CACHE_VERSION}
    code = plugin_code(dataset)
    if code:
        key["code"] = code
    return stable_hash(key)


def plugin_code(dataset: ResolvedDataset) -> dict:
    """{"world id" / "sensor id": hash of its source} for the dataset's plug-ins (not the built-ins)."""
    ids = (("world", dataset.world), ("sensor", dataset.sensor.get("kind")))
    hashes = {f"{kind} {id}": registry.code_hash(kind, id) for kind, id in ids if id is not None}
    return {name: value for name, value in hashes.items() if value is not None}


def make_scene(dataset: ResolvedDataset, seed: int, checked: bool = True):
    """The world generator's scene for `seed`: a Scene of the dataset's dimension, and (with
    `checked`) one an episode can mean something on (`check_scene`)."""
    world = registry.resolve("world", dataset.world)
    params = world.Params(**dataset.params)
    scene = world.generate(generator(derive_seed(seed, "scene")), params, dataset.dimension)
    if not isinstance(scene, Scene):
        raise PluginError(f"world {dataset.world!r}: generate returned {type(scene).__name__}, not a harness.contracts.scene.Scene")
    if scene.dimension != dataset.dimension:
        raise PluginError(f"world {dataset.world!r}: generate(..., dimension={dataset.dimension}) returned a "
                          f"{scene.dimension}D scene (use Scene.to_2d() for dimension 2)")
    if checked:
        check_scene(scene, f"world {dataset.world!r} (seed {seed})")
    return scene


def make_pose_graph(spec, scene, seed: int) -> pg.PoseGraph:
    rng = generator(derive_seed(seed, "pose_graph"))
    planar = scene.dimension == 2
    focus = np.asarray(scene.meta.get("focus", scene.centre), float)
    lo = np.asarray(spec.lo if spec.lo is not None else scene.workspace_lo, float)
    hi = np.asarray(spec.hi if spec.hi is not None else scene.workspace_hi, float)
    if planar:
        lo[2] = hi[2] = scene.plane_height
        focus[2] = scene.plane_height
    if spec.kind == "dome":
        radius = spec.radius or 0.6 * float(np.linalg.norm(np.subtract(scene.workspace_hi, scene.workspace_lo)))
        graph = pg.dome(focus, radius, spec.n, spec.elevation)
    elif spec.kind == "uniform":
        graph = pg.uniform(rng, spec.n, lo, hi, spec.look, focus, planar,
                           blocked=lambda points: scene.inside_any(points, margin=POSE_CLEARANCE))
    else:
        graph = pg.grid(rng, spec.counts, lo, hi, spec.look, focus, planar)
    return pg.PoseGraph(graph.positions, graph.rotations, spec.start)


def make_sensor(sensor_spec: dict):
    """The sensor a dataset's `sensor:` mapping names (`kind` and its parameters)."""
    params = dict(sensor_spec)
    kind = params.pop("kind")
    return registry.resolve("sensor", kind)(**params)


def render_instance(dataset: ResolvedDataset, seed: int, graph: pg.PoseGraph | None = None,
                    checked: bool = True) -> Instance:
    """Generate the world for `seed`, render every node (of `graph`, else of the dataset's
    pose graph), compute the covered sets. A recorded world's measurements are read, not
    rendered (`WorldGenerator.record`)."""
    world = registry.resolve("world", dataset.world)
    if getattr(world, "record", None) is not None and graph is None:
        return _recorded_instance(world, dataset, seed)
    scene = make_scene(dataset, seed, checked)
    graph = graph if graph is not None else make_pose_graph(dataset.pose_graph, scene, seed)
    sensor = make_sensor(dataset.sensor)
    grid = Grid.for_scene(scene, dataset.voxel_size)
    surface = surface_voxels([b.mesh() for b in scene.targets], grid)
    ranges, hit_body = sensor.render(scene, graph.positions, graph.rotations)
    is_target = np.array([b.is_target for b in scene.bodies] + [False])  # index -1: no body
    hit_kind = np.where(hit_body < 0, HIT_NONE, np.where(is_target[hit_body], HIT_TARGET, HIT_CLUTTER))
    return _instance(dataset, seed, scene, graph.positions, graph.rotations, graph.start, sensor.directions,
                     float(sensor.max_range), tuple(sensor.shape), ranges, hit_kind.astype(np.int8), grid, surface)


def _recorded_instance(world, dataset: ResolvedDataset, seed: int) -> Instance:
    """A recorded world's instance: its measurements as they were recorded; every surface
    voxel of its fused cloud is a target, every measured ray a target hit."""
    from ..contracts.world import Recording

    rec = world.record(generator(derive_seed(seed, "scene")), world.Params(**dataset.params), dataset.dimension,
                       dict(dataset.sensor), float(dataset.voxel_size))
    if not isinstance(rec, Recording):
        raise PluginError(f"world {dataset.world!r}: record returned {type(rec).__name__}, not a harness.contracts.world.Recording")
    grid = Grid.for_scene(rec.scene, dataset.voxel_size)
    linear = grid.index(np.asarray(rec.surface_points, float).reshape(-1, 3))
    surface = np.unique(linear[linear >= 0])
    hit_kind = np.where(np.asarray(rec.hit, bool), HIT_TARGET, HIT_NONE).astype(np.int8)
    start = min(dataset.pose_graph.start, len(rec.positions) - 1)
    return _instance(dataset, seed, rec.scene, np.asarray(rec.positions, float), np.asarray(rec.rotations, float), start,
                     np.asarray(rec.directions, float), float(rec.max_range), tuple(rec.image_shape),
                     np.asarray(rec.ranges, np.float32), hit_kind, grid, surface)


def _instance(dataset, seed, scene, positions, rotations, start, directions, max_range, image_shape, ranges,
              hit_kind, grid, surface) -> Instance:
    """The instance with its covered sets: node v covers the surface voxels its target hits
    fall into."""
    covered_mask = np.zeros((len(positions), len(surface)), bool)
    hits_total = hits_in_surface = 0
    for node in range(len(positions)):
        rays = hit_kind[node] == HIT_TARGET
        points = hit_points_inset(positions[node], directions[rays] @ rotations[node].T,
                                  ranges[node][rays].astype(np.float64))
        linear = grid.index(points)
        if len(surface):
            slot = np.clip(np.searchsorted(surface, linear), 0, len(surface) - 1)
            valid = surface[slot] == linear  # -1 (outside the grid) never matches
            covered_mask[node, slot[valid]] = True
        else:
            valid = np.zeros(len(linear), bool)
        hits_total += int((linear >= 0).sum())  # hits outside the grid are no coverage target
        hits_in_surface += int(valid.sum())
    return Instance(
        key=instance_key(dataset, seed), world=dataset.world, seed=int(seed), dimension=dataset.dimension,
        scene_json=scene.to_json(), scene_fingerprint=scene.fingerprint(),
        positions=positions, rotations=rotations, start=start,
        directions=directions, max_range=max_range, image_shape=image_shape,
        ranges=ranges, hit_kind=hit_kind, grid=grid, surface=surface, covered=pack_bits(covered_mask),
        target_hit_in_surface=hits_in_surface / hits_total if hits_total else 1.0,
    )


def _checksum(array: np.ndarray) -> str:
    return f"{zlib.crc32(np.ascontiguousarray(array)):08x}"


def save_instance(instance: Instance, cache_dir: Path) -> Path:
    """Write atomically: a temporary folder renamed into place. A damaged entry already
    there is replaced (swapped out, then removed)."""
    final = Path(cache_dir) / instance.key
    if final.exists() and load_instance(instance.key, cache_dir, quiet=True) is not None:
        return final
    try:
        _write_entry(instance, final)
    except OSError as exc:
        raise StoreError(f"{Path(cache_dir)}: cannot write the instance cache "
                         f"({exc.strerror or type(exc).__name__}: {str(exc)[:120]})") from None
    return final


def _write_entry(instance: Instance, final: Path) -> None:
    with atomic_path(final, directory=True, replace=True) as tmp:
        for name in _ARRAYS:
            np.save(tmp / f"{name}.npy", getattr(instance, name))
        meta = {"key": instance.key, "world": instance.world, "seed": instance.seed,
                "dimension": instance.dimension, "scene": instance.scene_json,
                "scene_fingerprint": instance.scene_fingerprint, "start": instance.start,
                "max_range": instance.max_range, "image_shape": list(instance.image_shape),
                "grid": {"lo": list(instance.grid.lo), "voxel_size": instance.grid.voxel_size,
                         "shape": list(instance.grid.shape)},
                "target_hit_in_surface": instance.target_hit_in_surface, "version": CACHE_VERSION,
                "checksums": {name: _checksum(getattr(instance, name)) for name in _ARRAYS}}
        (tmp / "meta.json").write_text(json.dumps(meta, sort_keys=True))


def load_instance(key: str, cache_dir: Path, quiet: bool = False) -> Instance | None:
    """The cached instance, or None when absent; a damaged or foreign entry (checksums,
    version, unreadable files) is reported in one line and None returned, to be rebuilt."""
    folder = Path(cache_dir) / key
    meta_path = folder / "meta.json"
    if not meta_path.exists():
        return None
    try:
        meta = json.loads(meta_path.read_text())
        if not isinstance(meta, dict) or meta.get("version") != CACHE_VERSION or meta.get("key") != key:
            raise ValueError(f"not a cache entry of this version (version {shorten(meta.get('version'))})"
                             if isinstance(meta, dict) else "meta.json holds no entry")
        arrays = {name: np.load(folder / f"{name}.npy", mmap_mode="r" if name == "ranges" else None)
                  for name in _ARRAYS}
        sums = meta.get("checksums") or {}
        bad = [name for name in _ARRAYS if sums.get(name) != _checksum(arrays[name])]
        if bad:
            raise ValueError(f"checksum mismatch in {', '.join(bad)}")
        grid = meta["grid"]
        return Instance(
            key=key, world=meta["world"], seed=meta["seed"], dimension=meta["dimension"],
            scene_json=meta["scene"], scene_fingerprint=meta["scene_fingerprint"], start=meta["start"],
            max_range=meta["max_range"], image_shape=tuple(meta["image_shape"]),
            grid=Grid(tuple(grid["lo"]), grid["voxel_size"], tuple(grid["shape"])),
            target_hit_in_surface=meta["target_hit_in_surface"], **arrays,
        )
    except Exception as exc:  # any damage: rebuild, never a wrong number
        if not quiet:
            print(f"notice: {folder}: damaged cache entry ({type(exc).__name__}: {str(exc)[:160]}); rebuilding it",
                  file=sys.stderr)
        return None


def build_instance(dataset: ResolvedDataset, seed: int, cache_dir: Path | None = None,
                   checked: bool = True) -> Instance:
    """The instance for (dataset, seed), from the cache if present (rendered otherwise);
    `checked`: refuse a degenerate world (`check_scene`, or no target seen from any node)."""
    if cache_dir is not None:
        cached = load_instance(instance_key(dataset, seed), cache_dir)
        if cached is not None:
            return cached
    instance = render_instance(dataset, seed, checked=checked)
    if checked and instance.visible_count == 0:
        raise DegenerateWorld(f"world {dataset.world!r} (seed {seed}): no node sees any target surface voxel "
                              f"({instance.n_surface} surface voxels): every reward would be 0")
    if cache_dir is not None:
        save_instance(instance, cache_dir)
    return instance
