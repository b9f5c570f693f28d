"""Atomic writes: the one mechanism every file and folder the harness writes goes
through. Content is written under a temporary name in the destination's folder, flushed,
and renamed into place, so a reader (or a resumed run) sees the old entry or the new one,
never half of one."""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path


def _shared_mode(path: Path, directory: bool) -> None:
    """mkstemp/mkdtemp make 0600/0700 entries; results are meant to be shared."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(path, (0o777 if directory else 0o666) & ~umask)


@contextlib.contextmanager
def atomic_path(path: Path, directory: bool = False, replace: bool = False):
    """Yield a temporary path beside `path`; when the block succeeds, rename it onto
    `path`. A file replaces the old one. A folder is put in place if none exists, or with
    `replace` swapped for the one there (which is then removed); without `replace` an
    existing folder wins (a concurrent writer's identical one). On failure nothing is left
    behind. Yields the temporary `Path`; write into it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if directory:
        tmp = Path(tempfile.mkdtemp(prefix=f".tmp-{path.name}-", dir=path.parent))
    else:
        fd, name = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
        os.close(fd)
        tmp = Path(name)
    try:
        yield tmp
        _shared_mode(tmp, directory)
        if directory:
            _place_folder(tmp, path, replace)
        else:
            os.replace(tmp, path)
    except BaseException:
        if directory:
            shutil.rmtree(tmp, ignore_errors=True)
        elif tmp.exists():
            tmp.unlink()
        raise


def _place_folder(tmp: Path, path: Path, replace: bool) -> None:
    if replace and path.exists():
        old = Path(tempfile.mkdtemp(prefix=f".old-{path.name}-", dir=path.parent))
        try:
            os.rename(path, old / path.name)
        except OSError:  # another process moved it first
            pass
        shutil.rmtree(old, ignore_errors=True)
    try:
        os.rename(tmp, path)
    except OSError:  # another process put one in place meanwhile: theirs is identical
        shutil.rmtree(tmp, ignore_errors=True)


def atomic_write(path: Path, data: bytes | str) -> None:
    """Write `data` (text is UTF-8 encoded) to `path` atomically, fsynced."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(data.encode() if isinstance(data, str) else data)
            f.flush()
            os.fsync(f.fileno())


_DIGESTS: dict = {}


def file_digest(path: Path) -> str:
    """sha256 of a file's bytes (cached per process by path, size and modification time)."""
    path = Path(path)
    stat = path.stat()
    key = (str(path), stat.st_size, stat.st_mtime_ns)
    if key not in _DIGESTS:
        import hashlib

        digest = hashlib.sha256()
        with open(path, "rb") as handle:
            for block in iter(lambda: handle.read(1 << 20), b""):
                digest.update(block)
        _DIGESTS[key] = digest.hexdigest()
    return _DIGESTS[key]


def files_fingerprint(paths) -> str:
    """One hash of the contents of `paths` (in the order given, names not included: a
    copy of the same data elsewhere has the same fingerprint)."""
    import hashlib

    digest = hashlib.sha256()
    for path in paths:
        digest.update(file_digest(path).encode())
    return digest.hexdigest()[:16]
