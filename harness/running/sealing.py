"""Sealed runs (docs/isolation.md): test-world seeds that depend on the root seed and on a
secret key, so that no plug-in can rebuild the test worlds from the suite file.

The key is 256 random bits, kept as 64 hex digits in `<results>/<suite>/seal.key` (mode
0600, made by the first sealed run) or in a file given with `--seal-key`. Only the
harness's main process and its workers read it; the manifest and the store record its
SHA-256, never the key. Training runs in a sandbox that is never handed the key, the
test seeds or a test instance, and cannot see the key's file (`contained_training`)."""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import ConfigError, HarnessError

KEY_NAME = "seal.key"
KEY_HEX_DIGITS = 64


@dataclass(frozen=True)
class Seal:
    """A sealed run's key (never printed: not in its repr) and the file it was read from."""

    key: bytes = field(repr=False)
    path: str

    @property
    def digest(self) -> str:
        """The key's SHA-256 (hex): what the manifest and the store record."""
        return hashlib.sha256(self.key).hexdigest()

    def world_seed(self, root: int, dataset: str, index: int) -> int:
        """The 63-bit seed of test world `index` of `dataset`: an HMAC-SHA256 of its name
        under the key (unknown without the key, whatever else is known)."""
        name = repr((int(root), "world", str(dataset), "test", int(index))).encode()
        return int.from_bytes(hmac.new(self.key, name, hashlib.sha256).digest()[:8], "little") >> 1

    def record(self) -> dict:
        return {"sha256": self.digest, "file": self.path}


def default_key_path(out_dir: Path) -> Path:
    return Path(out_dir) / KEY_NAME


def read_key(path: Path, where: str = "--seal-key") -> Seal:
    """The key in `path` (64 hex digits), or a one-line error naming the file."""
    path = Path(path)
    try:
        text = path.read_text().strip()
    except FileNotFoundError:
        raise ConfigError(f"{where}: no such file: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{where}: cannot read {path} ({type(exc).__name__})") from None
    try:
        key = bytes.fromhex(text)
    except ValueError:
        key = b""
    if len(key) * 2 != KEY_HEX_DIGITS:
        raise ConfigError(f"{where}: {path} is not a seal key (expected {KEY_HEX_DIGITS} hex digits)")
    return Seal(key, str(path.resolve()))


def create_key(path: Path) -> Seal:
    """A new random key in `path` (mode 0600), written whole or not at all; an existing
    key is never replaced."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(secrets.token_hex(KEY_HEX_DIGITS // 2) + "\n")
            f.flush()
            os.fsync(f.fileno())
        os.link(tmp, path)  # fails if a key is there already: it is kept
    except FileExistsError:
        pass
    finally:
        tmp.unlink(missing_ok=True)
    return read_key(path, "seal key")


def open_seal(out_dir: Path, key_file: str | Path | None, create: bool = True) -> tuple[Seal, bool]:
    """A sealed run's key: from `key_file`, else `<out_dir>/seal.key` (made with `create`
    where there is none). Returns (seal, whether it was made now)."""
    if key_file is not None:
        return read_key(Path(key_file)), False
    path = default_key_path(out_dir)
    if path.exists() or not create:
        return read_key(path, "seal key"), False
    return create_key(path), True


def check_store_seal(stored: dict | None, seal: Seal | None, where: Path, has_episodes: bool) -> None:
    """A store holds one kind of run: sealed with one key, or unsealed."""
    if stored is None:
        if seal is not None and has_episodes:
            raise HarnessError(f"{where}: holds an unsealed run's episodes; a sealed run needs a results folder of "
                               "its own (--results)")
        return
    if seal is None:
        raise HarnessError(f"{where}: holds a sealed run (key sha256 {stored['sha256'][:12]}...); run it sealed "
                           "(sealed: true or --sealed, with its key), or use another results folder")
    if stored["sha256"] != seal.digest:
        raise HarnessError(f"{where}: its test worlds were sealed with the key of sha256 {stored['sha256'][:12]}..., "
                           f"not with {seal.path} (sha256 {seal.digest[:12]}...)")


def stored_seal(store) -> Seal | None:
    """The seal of a stored sealed run (its key read again from the file the store names,
    checked against the recorded hash), or None for an unsealed one."""
    import json

    recorded = store.get_meta("seal")
    if not recorded:
        return None
    recorded = json.loads(recorded)
    seal = read_key(Path(recorded["file"]), f"{store.path}: the seal key")
    if seal.digest != recorded["sha256"]:
        raise HarnessError(f"{store.path}: the seal key {seal.path} is not the one its test worlds were sealed with "
                           f"(sha256 {recorded['sha256'][:12]}...)")
    return seal
