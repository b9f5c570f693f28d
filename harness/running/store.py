"""The episode store: one SQLite database per suite (`results/<suite>/episodes.sqlite`).
Each finished episode is one transaction, so a killed run loses only in-flight episodes
and never leaves a half-written row."""

from __future__ import annotations

import contextlib
import json
import os
import sqlite3
import time
from dataclasses import MISSING, dataclass, fields
from pathlib import Path

from ..errors import StoreError

FORMAT_VERSION = 1
STORE_NAME = "episodes.sqlite"

@dataclass(frozen=True)
class EpisodeRow:
    """One stored episode: the row the episode task returns and the store keeps (its
    columns, in order; the list and dict ones are stored as JSON)."""

    unit_id: str
    dataset: str
    split: str
    world_index: int
    world_seed: int
    instance_key: str
    policy: str
    policy_spec: dict
    problem: dict
    episode_seed: int
    nodes: list
    rewards: list
    cumulative: list
    final_reward: float
    travel: float
    steps: int
    wall_time: float
    replicate: int = 0  # which model of a trained policy played it (last: a store made before it gains it)
    visible_share: float = -1.0  # of the target surface, the share any node sees (-1: stored before it was kept)
    chamfer: float = -1.0  # metres, the observed target points against the surface (-1: stored before it was kept)
    fscore: float = -1.0  # at one voxel (harness.sensing.reconstruction; -1: stored before it was kept)
    travelled: list = ()  # metres travelled after each step t = 0..T (empty: stored before it was kept)
    chamfer_steps: list = ()  # the Chamfer distance after each step t = 0..T (empty: stored before it was kept)
    fscore_steps: list = ()  # the F-score after each step t = 0..T (empty: stored before it was kept)

    def as_dict(self) -> dict:
        return {c: getattr(self, c) for c in COLUMNS}


COLUMNS = tuple(f.name for f in fields(EpisodeRow))
_SQL = {"str": "TEXT", "int": "INTEGER", "float": "REAL", "dict": "TEXT", "list": "TEXT"}
_DEFAULTS = {f.name: f.default for f in fields(EpisodeRow) if f.default is not MISSING}
JSON_COLUMNS = tuple(f.name for f in fields(EpisodeRow) if f.type in ("dict", "list"))
_SCHEMA = ("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);\n"
           "CREATE TABLE IF NOT EXISTS episodes (\n"
           + ",\n".join(f"    {f.name} {_SQL[f.type]}{' PRIMARY KEY' if f.name == 'unit_id' else ' NOT NULL'}"
                        for f in fields(EpisodeRow)) + "\n);\n")


def _add_missing_columns(db) -> None:
    """Give a store made before a column existed that column (with its default), so that
    its rows read as they were written."""
    have = {row[1] for row in db.execute("PRAGMA table_info(episodes)")}
    for f in fields(EpisodeRow):
        if f.name not in have:
            default = f"'{json.dumps(list(f.default))}'" if f.name in JSON_COLUMNS else repr(f.default)
            db.execute(f"ALTER TABLE episodes ADD COLUMN {f.name} {_SQL[f.type]} NOT NULL DEFAULT {default}")


def check_writable(folder: Path) -> None:
    """Fail early (before anything is written) if `folder` cannot be created or written."""
    probe = folder
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise StoreError(f"{probe}: is not a directory (results would go to {folder})")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise StoreError(f"{probe}: results directory is not writable")


def remove_store(folder: Path) -> None:
    """Delete an empty store this run created (its database and journal files), and the
    folder if nothing else is in it."""
    folder = Path(folder)
    for suffix in ("", "-wal", "-shm", "-journal"):
        (folder / (STORE_NAME + suffix)).unlink(missing_ok=True)
    try:
        folder.rmdir()
    except OSError:  # not empty: something else lives there
        pass


class Store:
    """Episodes of one suite. Opening checks that the database belongs to `suite_name`
    and has this format version."""

    def __init__(self, folder: Path, suite_name: str, create: bool = True):
        self.folder = Path(folder)
        self.path = self.folder / STORE_NAME
        if not self.path.exists() and not create:
            raise StoreError(f"{self.path}: no results store here")
        if create:
            check_writable(self.folder)
            self.folder.mkdir(parents=True, exist_ok=True)
        try:
            self.db = sqlite3.connect(self.path, timeout=30)
            # one writer at a time from here: two runs starting at once cannot both create
            # the store, and neither sees it half made
            self.db.execute("BEGIN IMMEDIATE")
            tables = {row[0] for row in self.db.execute("SELECT name FROM sqlite_master WHERE type='table'")}
            meta = dict(self.db.execute("SELECT key, value FROM meta")) if "meta" in tables else {}
            problem = self._foreign(tables, meta, suite_name)
            if problem is None and not meta:
                for statement in _SCHEMA.split(";"):
                    if statement.strip():
                        self.db.execute(statement)
                self.db.executemany("INSERT OR IGNORE INTO meta VALUES (?, ?)",
                                    [("format", str(FORMAT_VERSION)), ("suite", suite_name)])
                meta = {"format": str(FORMAT_VERSION), "suite": suite_name}
            elif problem is None:
                _add_missing_columns(self.db)
            if problem is None:
                self.db.commit()
            else:
                self.db.rollback()
                self.db.close()
                raise StoreError(problem)
            self._when_free("PRAGMA journal_mode=WAL")
            self.db.execute("PRAGMA synchronous=FULL")
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{self.path}: not a usable results store ({exc})") from None
        self.suite_name = meta.get("suite", suite_name)
        self._identity = self._file_identity()

    def _file_identity(self):
        try:
            stat = self.path.stat()
        except OSError:
            return None
        return stat.st_dev, stat.st_ino

    def check_present(self) -> None:
        """Refuse to go on when the database file this store opened was deleted or replaced
        (the results folder removed mid-run): what it would store or report would be lost."""
        if self._file_identity() != self._identity:
            raise StoreError(f"{self.path}: the results store was deleted or replaced while the run was using it; "
                             "episodes stored since are lost: run the suite again")

    def _when_free(self, statement: str, patience: float = 30.0) -> None:
        """Run `statement`, retrying while another process holds the database: switching to
        WAL needs an exclusive lock, and SQLite answers "locked" at once (no busy wait) when
        the other run is inside its own first transaction."""
        deadline = time.monotonic() + patience
        while True:
            try:
                self.db.execute(statement)
                return
            except sqlite3.OperationalError as exc:
                if "locked" not in str(exc) or time.monotonic() > deadline:
                    raise
                time.sleep(0.02)

    def _foreign(self, tables: set, meta: dict, suite_name: str | None) -> str | None:
        """Why this database cannot be used (checked before anything is written), or None."""
        if tables and not meta:
            return f"{self.path}: not a results store of this tool (tables {sorted(tables)})"
        if meta and meta.get("format") != str(FORMAT_VERSION):
            return (f"{self.path}: store format {meta.get('format')!r}, this version reads {FORMAT_VERSION}; "
                    "move it away or use another results directory")
        if meta and suite_name is not None and meta.get("suite") != suite_name:
            return f"{self.path}: store belongs to suite {meta.get('suite')!r}, not {suite_name!r}"
        return None

    @contextlib.contextmanager
    def _guard(self, doing: str):
        """A damaged or full store is a one-line error naming it; what is stored stays usable."""
        try:
            yield
        except (sqlite3.DatabaseError, ValueError) as exc:  # ValueError: a row whose JSON is damaged
            hint = "; free space and run again to resume" if "full" in str(exc) else ""
            raise StoreError(f"{self.path}: cannot {doing} ({exc}){hint}") from None

    def count(self) -> int:
        with self._guard("read the episodes"):
            return int(self.db.execute("SELECT COUNT(*) FROM episodes").fetchone()[0])

    def done_ids(self) -> set[str]:
        with self._guard("read the episodes"):
            return {row[0] for row in self.db.execute("SELECT unit_id FROM episodes")}

    def put(self, row: dict) -> None:
        row = {**_DEFAULTS, **row}  # a row made before a column existed stores its default
        values = [json.dumps(row[c]) if c in JSON_COLUMNS else row[c] for c in COLUMNS]
        self.check_present()
        with self._guard("store an episode"), self.db:  # one transaction per episode
            self.db.execute(f"INSERT OR REPLACE INTO episodes VALUES ({', '.join('?' * len(COLUMNS))})", values)

    def rows(self, unit_ids=None) -> list[dict]:
        out = []
        wanted = set(unit_ids) if unit_ids is not None else None
        self.check_present()
        with self._guard("read the episodes"):
            for values in self.db.execute(f"SELECT {', '.join(COLUMNS)} FROM episodes ORDER BY unit_id"):
                row = dict(zip(COLUMNS, values))
                if wanted is not None and row["unit_id"] not in wanted:
                    continue
                for c in JSON_COLUMNS:
                    row[c] = json.loads(row[c])
                out.append(row)
        return out

    def set_meta(self, key: str, value: str) -> None:
        with self._guard("write the store's metadata"), self.db:
            self.db.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (key, value))

    def get_meta(self, key: str) -> str | None:
        with self._guard("read the store's metadata"):
            row = self.db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return row[0] if row else None

    def close(self) -> None:
        self.db.close()
