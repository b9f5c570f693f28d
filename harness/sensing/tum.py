"""Recorded RGB-D sequences in the TUM RGB-D format (Sturm et al. 2012), read and written.

A sequence is a folder with `depth.txt` and `groundtruth.txt` (and `rgb.txt`, which the
loader does not need): lines `timestamp path` and `timestamp tx ty tz qx qy qz qw`,
comments starting with '#'. Depth images are 16-bit single-channel PNGs, metres x 5000,
0 where the sensor measured nothing. A ground-truth pose is the optical centre in the
world, camera axes x right, y down, z forward (OpenCV); the harness's sensor frame is
OpenGL's (y up, looking along -z), so R_gl = R_cv diag(1, -1, -1).

Open3D does the image I/O and the TSDF fusion of the coverage target. Lens distortion is
not modelled (the TUM images are used as pinhole images)."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import DataError
from ..contracts.scene import open3d_module

DEPTH_FACTOR = 5000.0  # TUM: depth PNG value per metre
INTRINSICS = {  # fx, fy, cx, cy of the TUM cameras (the "ROS default" ones for fr3)
    "fr1": (517.3, 516.5, 318.6, 255.3),
    "fr2": (520.9, 521.0, 325.1, 249.7),
    "fr3": (535.4, 539.2, 320.1, 247.6),
}
INTRINSICS_FILE = "intrinsics.txt"  # written by export-tum: "fx fy cx cy"
FLIP = np.diag([1.0, -1.0, -1.0])  # OpenCV camera axes <-> OpenGL camera axes


def read_list(path: Path, columns: int) -> tuple[np.ndarray, list[list[str]]]:
    """(timestamps, the other columns) of a TUM list file; `DataError` naming the file and
    line for a missing file or a line that does not parse."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such file (a TUM sequence needs {path.name})")
    stamps, rows = [], []
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise DataError(f"{path}: cannot read ({exc})") from None
    for number, line in enumerate(lines, 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        parts = line.replace(",", " ").split()
        if len(parts) != columns:
            raise DataError(f"{path}:{number}: expected {columns} columns, got {len(parts)}")
        try:
            stamps.append(float(parts[0]))
        except ValueError:
            raise DataError(f"{path}:{number}: the timestamp {parts[0][:40]!r} is not a number") from None
        if not np.isfinite(stamps[-1]):
            raise DataError(f"{path}:{number}: the timestamp {parts[0][:40]!r} is not a finite number")
        rows.append(parts[1:])
    if not stamps:
        raise DataError(f"{path}: holds no entries")
    return np.asarray(stamps, float), rows


def read_groundtruth(folder: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(timestamps (m,), positions (m, 3), OpenCV camera-to-world rotations (m, 3, 3))."""
    from scipy.spatial.transform import Rotation

    path = Path(folder) / "groundtruth.txt"
    stamps, rows = read_list(path, 8)
    try:
        values = np.asarray(rows, float)
    except ValueError:
        raise DataError(f"{path}: a pose value is not a number") from None
    if not np.all(np.isfinite(values)):
        raise DataError(f"{path}: a pose value is not finite")
    norms = np.linalg.norm(values[:, 3:], axis=1)
    if np.any(norms < 1e-6):
        raise DataError(f"{path}: a quaternion is zero (line of timestamp {stamps[np.argmax(norms < 1e-6)]:.4f})")
    rotations = Rotation.from_quat(values[:, 3:] / norms[:, None]).as_matrix()  # (qx, qy, qz, qw)
    order = np.argsort(stamps, kind="stable")
    return stamps[order], values[order, :3], rotations[order]


def associate(depth_stamps: np.ndarray, gt_stamps: np.ndarray, max_difference: float) -> np.ndarray:
    """For each depth frame the index of the nearest ground-truth pose, -1 when none is
    within `max_difference` seconds (TUM's associate.py, nearest in time)."""
    right = np.clip(np.searchsorted(gt_stamps, depth_stamps), 0, len(gt_stamps) - 1)
    left = np.clip(right - 1, 0, len(gt_stamps) - 1)
    nearest = np.where(np.abs(gt_stamps[left] - depth_stamps) <= np.abs(gt_stamps[right] - depth_stamps), left, right)
    return np.where(np.abs(gt_stamps[nearest] - depth_stamps) <= max_difference, nearest, -1)


def folder_intrinsics(folder: Path, intrinsics) -> tuple[float, float, float, float]:
    """fx, fy, cx, cy: given as four numbers, by camera name (fr1, fr2, fr3), or "auto": the
    folder's intrinsics.txt, else the freiburg number in the folder's name."""
    folder = Path(folder)
    if isinstance(intrinsics, (list, tuple)):
        values = tuple(float(v) for v in intrinsics)
        if len(values) != 4 or not np.isfinite(values).all() or min(values[:2]) <= 0:
            raise DataError(f"intrinsics {values}: expected four finite numbers fx, fy, cx, cy, focal lengths positive")
        return values
    if intrinsics != "auto":
        return INTRINSICS[intrinsics]
    path = folder / INTRINSICS_FILE
    if path.is_file():
        rows = [ln.split() for ln in path.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
        try:
            values = tuple(float(v) for v in rows[0])
        except (IndexError, ValueError):
            raise DataError(f"{path}: expected one line 'fx fy cx cy'") from None
        if len(values) != 4 or not np.isfinite(values).all() or min(values[:2]) <= 0:
            raise DataError(f"{path}: expected one line 'fx fy cx cy' of finite numbers with positive focal lengths")
        return values
    for number in ("1", "2", "3"):
        if f"freiburg{number}" in folder.name:
            return INTRINSICS[f"fr{number}"]
    raise DataError(f"{folder}: cannot tell the camera (no {INTRINSICS_FILE}, no 'freiburg1/2/3' in the name): "
                    "give intrinsics: fr1, fr2, fr3 or [fx, fy, cx, cy]")


def read_depth(path: Path) -> np.ndarray:
    """A depth PNG as (h, w) uint16; `DataError` naming the file when it is missing,
    unreadable or not 16-bit single-channel."""
    o3d = open3d_module()

    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such depth image")
    image = o3d.t.io.read_image(str(path))
    if image.rows == 0 or image.columns == 0:
        raise DataError(f"{path}: cannot read it as an image")
    if image.dtype != o3d.core.uint16 or image.channels != 1:
        raise DataError(f"{path}: a depth image must be a 16-bit single-channel PNG "
                        f"(got {str(image.dtype).lower()} with {image.channels} channel(s))")
    return image.as_tensor().numpy()[:, :, 0]


@dataclass(frozen=True)
class Sequence:
    """A TUM sequence's depth frames that have a ground-truth pose."""

    folder: Path
    files: tuple[Path, ...]      # depth PNGs, in time order
    stamps: np.ndarray           # (n,) seconds
    positions: np.ndarray        # (n, 3)
    rotations_cv: np.ndarray     # (n, 3, 3) OpenCV camera-to-world
    intrinsics: tuple[float, float, float, float]
    shape: tuple[int, int]       # depth image (h, w)

    @property
    def rotations(self) -> np.ndarray:
        """OpenGL camera-to-world rotations (the harness's sensor frame)."""
        return self.rotations_cv @ FLIP


def open_sequence(folder: Path, intrinsics="auto", max_difference: float = 0.02, min_frames: int = 1) -> Sequence:
    """The associated frames of a TUM folder (the first depth image is read for the size)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise DataError(f"{folder}: no such folder")
    depth_stamps, rows = read_list(folder / "depth.txt", 2)
    gt_stamps, positions, rotations = read_groundtruth(folder)
    for name, stamps in (("depth.txt", depth_stamps), ("groundtruth.txt", gt_stamps)):
        steps = np.diff(stamps)
        if (steps <= 0).any():  # association by time needs each frame and pose at a time of its own
            at = int(np.argmax(steps <= 0)) + 1
            raise DataError(f"{folder / name}: timestamps must increase from entry to entry (entry {at + 1}, "
                            f"{stamps[at]:.6f}, follows {stamps[at - 1]:.6f})")
    match = associate(depth_stamps, gt_stamps, max_difference)
    kept = np.flatnonzero(match >= 0)
    if len(kept) < min_frames:
        raise DataError(f"{folder / 'depth.txt'}: {len(kept)} of {len(depth_stamps)} depth timestamps associate with "
                        f"a ground-truth pose within {max_difference} s (groundtruth.txt spans "
                        f"{gt_stamps[0]:.3f}-{gt_stamps[-1]:.3f}); {min_frames} needed")
    kept = kept[np.argsort(depth_stamps[kept], kind="stable")]
    files = tuple(folder / rows[i][0] for i in kept)
    first = read_depth(files[0])
    return Sequence(folder, files, depth_stamps[kept], positions[match[kept]], rotations[match[kept]],
                    folder_intrinsics(folder, intrinsics), first.shape)


def pixel_grid(shape: tuple[int, int], step: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns (flattened) of every `step`-th pixel, starting at step // 2."""
    rows = np.arange(step // 2, shape[0], step)
    cols = np.arange(step // 2, shape[1], step)
    r, c = np.meshgrid(rows, cols, indexing="ij")
    return r.reshape(-1), c.reshape(-1)


def ray_directions(intrinsics, rows: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit directions (R, 3) in the OpenGL sensor frame of the given pixels, and the
    factor (R,) from depth along the optical axis to range along the ray."""
    fx, fy, cx, cy = intrinsics
    cv = np.stack([(cols - cx) / fx, (rows - cy) / fy, np.ones(len(rows))], -1)
    norm = np.linalg.norm(cv, axis=1)
    return (cv / norm[:, None]) @ FLIP, norm


def subsample(rng: np.random.Generator, positions: np.ndarray, rotations: np.ndarray, n: int, method: str,
              angle_weight: float = 0.5) -> np.ndarray:
    """Indices (sorted, in time order) of `n` frames. "farthest": farthest-point sampling
    from a random first frame, distance = metres + `angle_weight` x radians between view
    directions; "stride": every len/n-th frame from a random offset."""
    total = len(positions)
    if n >= total:
        return np.arange(total)
    if method == "stride":
        step = total / n
        return np.unique((rng.uniform(0, step) + step * np.arange(n)).astype(int).clip(0, total - 1))
    forward = -rotations[:, :, 2]
    chosen = [int(rng.integers(total))]
    best = np.full(total, np.inf)
    for _ in range(n - 1):
        last = chosen[-1]
        angle = np.arccos(np.clip(forward @ forward[last], -1.0, 1.0))
        best = np.minimum(best, np.linalg.norm(positions - positions[last], axis=1) + angle_weight * angle)
        best[chosen] = -1.0
        chosen.append(int(np.argmax(best)))
    return np.sort(np.asarray(chosen))


@functools.lru_cache(maxsize=8)
def fused_surface(folder: str, intrinsics, max_difference: float, frames: int, voxel: float,
                  far: float, near: float, contents: str = "") -> np.ndarray:
    """Points (m, 3) of the surface fused (Open3D's TSDF voxel block grid, voxel `voxel`,
    truncation 4 voxels) from `frames` depth frames spread evenly over the sequence, depth
    clipped to [near, far]. Cached per process; `contents` (a fingerprint of the files)
    keys the cache, so files changed on disk are fused again."""
    o3d = open3d_module()

    seq = open_sequence(Path(folder), intrinsics, max_difference)
    picks = np.unique(np.linspace(0, len(seq.files) - 1, min(frames, len(seq.files))).astype(int))
    fx, fy, cx, cy = seq.intrinsics
    camera = o3d.core.Tensor([[fx, 0, cx], [0, fy, cy], [0, 0, 1]], o3d.core.float64)
    cpu = o3d.core.Device("CPU:0")
    grid = o3d.t.geometry.VoxelBlockGrid(attr_names=("tsdf", "weight"), attr_dtypes=(o3d.core.float32, o3d.core.float32),
                                         attr_channels=((1), (1)), voxel_size=voxel, block_resolution=8,
                                         block_count=100_000, device=cpu)
    for k in picks:
        raw = read_depth(seq.files[k])
        if raw.shape != seq.shape:
            raise DataError(f"{seq.files[k]}: {raw.shape[1]}x{raw.shape[0]} pixels, the sequence's first depth "
                            f"image has {seq.shape[1]}x{seq.shape[0]}")
        raw = np.where(raw >= near * DEPTH_FACTOR, raw, 0).astype(np.uint16)
        depth = o3d.t.geometry.Image(o3d.core.Tensor(np.ascontiguousarray(raw)[:, :, None]))
        camera_to_world = np.eye(4)
        camera_to_world[:3, :3] = seq.rotations_cv[k]
        camera_to_world[:3, 3] = seq.positions[k]
        extrinsic = o3d.core.Tensor(np.linalg.inv(camera_to_world), o3d.core.float64)
        blocks = grid.compute_unique_block_coordinates(depth, camera, extrinsic, DEPTH_FACTOR, far)
        grid.integrate(blocks, depth, camera, extrinsic, DEPTH_FACTOR, far, 4.0)  # truncation: 4 voxels
    return grid.extract_point_cloud().point.positions.numpy().astype(float)


# ---- writing ----------------------------------------------------------------------------

def write_sequence(folder: Path, stamps, positions, rotations_gl, depth_images, rgb_images, intrinsics) -> None:
    """A TUM folder: rgb/ and depth/ PNGs, rgb.txt, depth.txt, groundtruth.txt and
    intrinsics.txt. `depth_images` are metres (h, w) float (0: nothing measured)."""
    o3d = open3d_module()
    from scipy.spatial.transform import Rotation

    folder = Path(folder)
    (folder / "rgb").mkdir(parents=True)
    (folder / "depth").mkdir()
    rgb_lines = ["# color images", "# timestamp filename"]
    depth_lines = ["# depth maps", "# timestamp filename"]
    gt_lines = ["# ground truth trajectory", "# timestamp tx ty tz qx qy qz qw"]
    for stamp, position, rotation, depth, rgb in zip(stamps, positions, rotations_gl, depth_images, rgb_images):
        name = f"{stamp:.6f}.png"
        raw = np.clip(np.round(np.asarray(depth) * DEPTH_FACTOR), 0, 65535).astype(np.uint16)
        o3d.t.io.write_image(str(folder / "depth" / name), o3d.t.geometry.Image(o3d.core.Tensor(raw[:, :, None])))
        o3d.t.io.write_image(str(folder / "rgb" / name), o3d.t.geometry.Image(o3d.core.Tensor(np.ascontiguousarray(rgb))))
        rgb_lines.append(f"{stamp:.6f} rgb/{name}")
        depth_lines.append(f"{stamp:.6f} depth/{name}")
        q = Rotation.from_matrix(np.asarray(rotation) @ FLIP).as_quat()  # (qx, qy, qz, qw)
        gt_lines.append(f"{stamp:.6f} " + " ".join(f"{v:.6f}" for v in (*position, *q)))
    (folder / "rgb.txt").write_text("\n".join(rgb_lines) + "\n")
    (folder / "depth.txt").write_text("\n".join(depth_lines) + "\n")
    (folder / "groundtruth.txt").write_text("\n".join(gt_lines) + "\n")
    (folder / INTRINSICS_FILE).write_text("# fx fy cx cy (pinhole, pixels)\n" + " ".join(f"{v:.4f}" for v in intrinsics) + "\n")
