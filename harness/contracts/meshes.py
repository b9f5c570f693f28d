"""Triangle meshes read from files (trimesh: OBJ, PLY, STL, GLB/GLTF, OFF, ...), checked
and repaired once, with one-line errors that name the file.

Repairs (documented in docs/worlds.md, "Mesh worlds and your own meshes"): a file holding a scene (several
geometries, e.g. GLB) is flattened into one mesh; duplicate vertices are merged,
degenerate and duplicate faces dropped. A mesh that is not watertight is used as it is:
ray casting and surface voxels need triangles only, not a closed volume."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import DataError

MESH_SUFFIXES = (".obj", ".ply", ".stl", ".glb", ".gltf", ".off", ".dae")


def is_mesh_file(path: Path) -> bool:
    return path.is_file() and path.suffix.lower() in MESH_SUFFIXES


def mesh_files(folder: Path) -> list[Path]:
    """The mesh files directly inside `folder` (sorted by name, so a seed picks the same one
    on every machine)."""
    return sorted((p for p in Path(folder).iterdir() if is_mesh_file(p)), key=lambda p: p.name)


def load_mesh(path: Path):
    """The file's triangles as one `trimesh.Trimesh` (repaired, see the module doc);
    `DataError` naming the file when it is missing, unreadable or holds no triangles."""
    import trimesh

    path = Path(path)
    if not path.exists():
        raise DataError(f"{path}: no such mesh file")
    if not path.is_file():
        raise DataError(f"{path}: is not a file")
    for process in (False, True):  # unprocessed first: processing drops non-finite vertices silently
        try:
            loaded = trimesh.load(str(path), force="mesh", process=process)
        except Exception as exc:  # trimesh raises many kinds for a damaged or foreign file
            raise DataError(f"{path}: cannot read it as a mesh ({type(exc).__name__}: {str(exc)[:120]})") from None
        if isinstance(loaded, list) or not isinstance(loaded, trimesh.Trimesh):
            raise DataError(f"{path}: holds no triangle mesh (got {type(loaded).__name__})")
        if len(loaded.faces) == 0 or len(loaded.vertices) < 3:
            raise DataError(f"{path}: holds no triangles")
        vertices = np.asarray(loaded.vertices, float)
        bad = int((~np.isfinite(vertices).all(axis=1)).sum())
        if bad:
            raise DataError(f"{path}: {bad} of its {len(vertices)} vertices are not finite numbers (nan or inf)")
    loaded.update_faces(loaded.nondegenerate_faces())
    loaded.update_faces(loaded.unique_faces())
    loaded.remove_unreferenced_vertices()
    if len(loaded.faces) == 0 or float(loaded.extents.max()) <= 0.0:
        raise DataError(f"{path}: holds only degenerate triangles")
    return trimesh.Trimesh(vertices=np.asarray(loaded.vertices, float), faces=np.asarray(loaded.faces, np.int64),
                           process=False)
