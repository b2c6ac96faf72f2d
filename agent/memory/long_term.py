"""The robot's long-term memory (paper §3.2, §4.2), persistent in SQLite.

Long-term memory (SQLite): the sample segment (every demonstration, stored as its formats.md
JSON plus its cylindrical sample) and the spatial-relation segment (per relation: prior
knowledge, the current model's parameters, the number of demonstrations, and when and from
which demonstration it was last updated). Every change is one transaction, so a killed
process leaves either the old or the new model, never a mix. A file that is not a
spatial-teach memory is refused with MemoryFileError and never written to.
"""

from __future__ import annotations

import json
import logging
import sqlite3
from dataclasses import asdict, dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable

import numpy as np

from agent.model.cylindrical import CylindricalDistribution
from agent.core.errors import FormatError, MemoryFileError
from agent.core.formats import dump_demonstration, parse_demonstration
from agent.model.learning import LearnedModel, ModelConfig, add_sample, demonstration_coords, stream_of
from agent.core.outcomes import GroundedCommand
from agent.core.relations import DEFAULT_RELATIONS, RelationRegistry, RelationSpec
from agent.core.world import Demonstration, Scene

logger = logging.getLogger(__name__)

APPLICATION_ID = 0x53544D45  # "STME": marks the SQLite file as ours (PRAGMA application_id)
FORMAT = "spatial-teach memory"
SCHEMA_VERSION = 1
MODES = ("incremental", "batch")

_SCHEMA = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE relations (id TEXT PRIMARY KEY, spec TEXT NOT NULL);
CREATE TABLE samples (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    id TEXT NOT NULL UNIQUE,
    relation TEXT NOT NULL,
    demonstration TEXT NOT NULL,
    r REAL NOT NULL, phi REAL NOT NULL, h REAL NOT NULL,
    added_at TEXT NOT NULL
);
CREATE INDEX samples_by_relation ON samples (relation, seq);
CREATE TABLE models (
    relation TEXT PRIMARY KEY,
    params TEXT NOT NULL,
    n_demonstrations INTEGER NOT NULL,
    updated_at TEXT NOT NULL,
    last_demo_id TEXT NOT NULL
);
"""



@dataclass(frozen=True)
class RelationEntry:
    """One entity of the spatial-relation segment."""

    spec: RelationSpec
    params: CylindricalDistribution | None
    """The current model; None before the first demonstration."""
    n_demonstrations: int
    updated_at: str | None
    """ISO 8601 UTC time of the last model update."""
    last_demo_id: str | None
    """The demonstration that update learned from (or, after an undo, the newest one remaining)."""


def _utc_now() -> datetime:
    return datetime.now(timezone.utc)


class LongTermMemory:
    """Samples and relation models in one SQLite file (or ":memory:"), one transaction per update.

    mode "incremental" computes the new model from the stored model and the new sample only;
    "batch" refits from every stored sample. Both give the same model (up to rounding).
    """

    def __init__(self, path: str | Path, *, mode: str = "incremental", config: ModelConfig = ModelConfig(),
                 clock: Callable[[], datetime] = _utc_now) -> None:
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        self.path = str(path)
        self.mode = mode
        self.config = config
        self._clock = clock
        self._conn = _connect(self.path)
        try:
            self._check_or_create()
            self.relations = RelationRegistry(DEFAULT_RELATIONS)
            for (spec_json,) in self._query("SELECT spec FROM relations ORDER BY rowid").fetchall():
                self.relations.add(self._parse_spec(spec_json))
            self._adopt_config()
        except Exception:
            self._conn.close()
            raise

    # --- opening ------------------------------------------------------------------------------

    def _header(self) -> tuple[int, set[str]]:
        try:
            app_id = self._conn.execute("PRAGMA application_id").fetchone()[0]
            tables = {r[0] for r in self._conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        except sqlite3.DatabaseError as e:
            raise self._error(f"not a spatial-teach memory (not an SQLite database: {e})") from None
        return int(app_id), tables

    def _check_or_create(self) -> None:
        app_id, tables = self._header()
        if app_id == 0 and not tables:
            if self._create():
                return
            app_id, tables = self._header()  # another process got there first: check what it made
        if app_id != APPLICATION_ID or "meta" not in tables:
            raise self._error("not a spatial-teach memory (an SQLite database of something else); refusing to touch it")
        meta = dict(self._query("SELECT key, value FROM meta"))
        if meta.get("format") != FORMAT:
            raise self._error("not a spatial-teach memory (its meta table names another format)")
        version = meta.get("schema_version", "?")
        if version != str(SCHEMA_VERSION):
            raise self._error(f"memory schema version {version}, but this spatial-teach reads version {SCHEMA_VERSION}")
        try:
            problems = [r[0] for r in self._conn.execute("PRAGMA quick_check")]
        except sqlite3.DatabaseError as e:
            raise self._error(f"the memory file is corrupt ({e})") from None
        if problems != ["ok"]:
            raise self._error(f"the memory file is corrupt ({'; '.join(problems[:3])})")

    def _create(self) -> bool:
        """Initialise an empty file; False if another process initialised it first (then check it)."""
        with self._transaction():
            if self._conn.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()[0]:
                return False
            for statement in filter(str.strip, _SCHEMA.split(";")):
                self._conn.execute(statement)
            self._conn.executemany("INSERT INTO meta VALUES (?, ?)", [
                ("format", FORMAT), ("schema_version", str(SCHEMA_VERSION)),
                ("model_config", json.dumps(asdict(self.config), sort_keys=True)),
                ("created_at", self._clock().isoformat(timespec="seconds")),
            ])
            self._conn.execute(f"PRAGMA application_id = {APPLICATION_ID}")
            self._conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
        return True

    def _adopt_config(self) -> None:
        """Models learned under another ModelConfig are refitted from their samples, in one transaction."""
        wanted = json.dumps(asdict(self.config), sort_keys=True)
        (stored,) = self._query("SELECT value FROM meta WHERE key = 'model_config'").fetchone() or (None,)
        if stored == wanted:
            return
        logger.warning("%s: model configuration changed; refitting every relation from its samples", self.path)
        with self._transaction():
            for seq, demo_json in self._query("SELECT seq, demonstration FROM samples").fetchall():
                demo = self._parse_demo(demo_json)
                spec = self.relations[demo.relation]
                r, phi, h = demonstration_coords(demo, spec, self.config)
                self._conn.execute("UPDATE samples SET r = ?, phi = ?, h = ? WHERE seq = ?", (r, phi, h, seq))
            for (rid,) in self._query("SELECT relation FROM models").fetchall():
                self._refit(rid)
            self._conn.execute("INSERT OR REPLACE INTO meta VALUES ('model_config', ?)", (wanted,))

    # --- prior knowledge ------------------------------------------------------------------------

    def add_relation(self, spec: RelationSpec) -> None:
        """Learn a new relation name at run time (persisted); re-adding the same spec is a no-op."""
        known = self.relations.get(spec.id)
        if known is not None:
            if known != spec:
                raise ValueError(f"relation '{spec.id}' already exists with a different definition")
            return
        RelationRegistry([spec])  # validates the id before anything is written
        with self._transaction():
            self._conn.execute("INSERT INTO relations VALUES (?, ?)", (spec.id, json.dumps(spec.to_dict())))
        self.relations.add(spec)

    # --- reading ----------------------------------------------------------------------------------

    def distribution(self, relation_id: str) -> CylindricalDistribution | None:
        row = self._query("SELECT params FROM models WHERE relation = ?", (relation_id,)).fetchone()
        return None if row is None else self._parse_params(row[0])

    def model(self, relation_id: str) -> LearnedModel | None:
        """The current model of a relation as a PlacementModel; None if it has none (or is unknown)."""
        spec = self.relations.get(relation_id)
        if spec is None:
            return None
        dist = self.distribution(relation_id)
        return None if dist is None else LearnedModel(dist, spec, self.config)

    def entry(self, relation_id: str) -> RelationEntry | None:
        """Prior knowledge plus the learned state of a relation; None for an unknown relation."""
        spec = self.relations.get(relation_id)
        if spec is None:
            return None
        row = self._query("SELECT params, n_demonstrations, updated_at, last_demo_id FROM models WHERE relation = ?",
                          (relation_id,)).fetchone()
        if row is None:
            return RelationEntry(spec, None, 0, None, None)
        return RelationEntry(spec, self._parse_params(row[0]), int(row[1]), row[2], row[3])

    def entries(self) -> list[RelationEntry]:
        return [e for e in (self.entry(s.id) for s in self.relations) if e is not None]

    def demonstrations(self, relation_id: str | None = None) -> list[Demonstration]:
        """The sample segment in the order the demonstrations were given."""
        if relation_id is None:
            rows = self._query("SELECT demonstration FROM samples ORDER BY seq")
        else:
            rows = self._query("SELECT demonstration FROM samples WHERE relation = ? ORDER BY seq", (relation_id,))
        return [self._parse_demo(d) for (d,) in rows.fetchall()]

    def __len__(self) -> int:
        """The number of stored demonstrations."""
        return int(self._query("SELECT COUNT(*) FROM samples").fetchone()[0])

    def __bool__(self) -> bool:
        return True  # an empty memory is still a memory: keep `memory or default` from replacing it

    # --- learning -----------------------------------------------------------------------------------

    def add_demonstration(self, demo: Demonstration) -> RelationEntry:
        """Store a demonstration and update its relation's model, in one transaction."""
        spec = self.relations.get(demo.relation)
        if spec is None:
            raise ValueError(f"unknown relation '{demo.relation}': add it with add_relation first")
        # Learn from the demonstration exactly as stored (formats.md rounding), so that a later
        # batch refit from the stored samples reproduces this update.
        stored = dump_demonstration(demo)
        demo = parse_demonstration(stored)
        x = demonstration_coords(demo, spec, self.config)
        now = self._clock().isoformat(timespec="seconds")
        with self._transaction():
            try:
                self._conn.execute(
                    "INSERT INTO samples (id, relation, demonstration, r, phi, h, added_at) VALUES (?, ?, ?, ?, ?, ?, ?)",
                    (demo.id, demo.relation, json.dumps(stored, separators=(",", ":")), *map(float, x), now))
            except sqlite3.IntegrityError:
                raise ValueError(f"a demonstration with id '{demo.id}' is already in memory") from None
            if self.mode == "batch":
                self._refit(demo.relation, now)
            else:
                row = self._query("SELECT params, n_demonstrations FROM models WHERE relation = ?",
                                  (demo.relation,)).fetchone()
                old = None if row is None else self._parse_params(row[0])
                dist = add_sample(old, x, demo.id, self.config)
                self._store_model(demo.relation, dist, (row[1] if row else 0) + 1, now, demo.id)
        entry = self.entry(demo.relation)
        assert entry is not None
        return entry

    def _refit(self, relation_id: str, now: str | None = None) -> None:
        """Batch update from the stored samples (inside a transaction); no samples -> no model."""
        rows = self._query("SELECT id, r, phi, h FROM samples WHERE relation = ? ORDER BY seq", (relation_id,)).fetchall()
        if not rows:
            self._conn.execute("DELETE FROM models WHERE relation = ?", (relation_id,))
            return
        stream = stream_of(np.array([r[1:] for r in rows], float), rows[0][0], self.config)
        dist = CylindricalDistribution.fit(stream, self.config.kappa_max)
        self._store_model(relation_id, dist, len(rows), now or self._clock().isoformat(timespec="seconds"), rows[-1][0])

    def _store_model(self, relation_id: str, dist: CylindricalDistribution, n_demos: int, now: str, demo_id: str) -> None:
        self._conn.execute("INSERT OR REPLACE INTO models VALUES (?, ?, ?, ?, ?)",
                           (relation_id, json.dumps(dist.to_dict()), n_demos, now, demo_id))

    def undo_last(self, relation_id: str | None = None) -> Demonstration | None:
        """Remove the newest demonstration (of a relation, or of any) and refit exactly from the rest."""
        with self._transaction():
            if relation_id is None:
                row = self._query("SELECT seq, relation, demonstration FROM samples ORDER BY seq DESC LIMIT 1").fetchone()
            else:
                row = self._query("SELECT seq, relation, demonstration FROM samples WHERE relation = ? "
                                  "ORDER BY seq DESC LIMIT 1", (relation_id,)).fetchone()
            if row is None:
                return None
            self._conn.execute("DELETE FROM samples WHERE seq = ?", (row[0],))
            self._refit(row[1])
        return self._parse_demo(row[2])

    def forget(self, relation_id: str) -> int:
        """Drop a relation's samples and model (its prior knowledge stays); the number of demonstrations dropped."""
        with self._transaction():
            n = self._conn.execute("DELETE FROM samples WHERE relation = ?", (relation_id,)).rowcount
            self._conn.execute("DELETE FROM models WHERE relation = ?", (relation_id,))
        return int(n)

    def reset(self) -> None:
        """Forget everything learned: samples, models and relations taught at run time."""
        with self._transaction():
            for table in ("samples", "models", "relations"):
                self._conn.execute(f"DELETE FROM {table}")
        self.relations = RelationRegistry(DEFAULT_RELATIONS)

    # --- plumbing ------------------------------------------------------------------------------------

    def close(self) -> None:
        self._conn.close()

    def __enter__(self) -> LongTermMemory:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _transaction(self) -> _Transaction:
        return _Transaction(self)

    def _query(self, sql: str, params: tuple[Any, ...] = ()) -> sqlite3.Cursor:
        try:
            return self._conn.execute(sql, params)
        except sqlite3.DatabaseError as e:
            raise self._error(f"cannot read the memory ({e})") from None

    def _error(self, message: str) -> MemoryFileError:
        return MemoryFileError(f"{self.path}: {message}")

    def _parse_spec(self, text: str) -> RelationSpec:
        try:
            return RelationSpec.from_dict(json.loads(text))
        except (ValueError, KeyError, TypeError) as e:
            raise self._error(f"a stored relation is corrupt ({e!r})") from None

    def _parse_params(self, text: str) -> CylindricalDistribution:
        try:
            return CylindricalDistribution.from_dict(json.loads(text))
        except ValueError as e:
            raise self._error(f"a stored model is corrupt ({e})") from None

    def _parse_demo(self, text: str) -> Demonstration:
        try:
            return parse_demonstration(json.loads(text))
        except (ValueError, FormatError) as e:
            raise self._error(f"a stored demonstration is corrupt ({e})") from None


class _Transaction:
    """BEGIN IMMEDIATE ... COMMIT, or ROLLBACK on any error: all of an update or none of it."""

    def __init__(self, memory: LongTermMemory) -> None:
        self.memory = memory
        self.conn = memory._conn

    def __enter__(self) -> None:
        try:
            self.conn.execute("BEGIN IMMEDIATE")
        except sqlite3.DatabaseError as e:
            raise self.memory._error(f"cannot write the memory ({e})") from None

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: object) -> None:
        if exc_type is not None:
            if self.conn.in_transaction:
                self.conn.execute("ROLLBACK")
            if isinstance(exc, sqlite3.DatabaseError):  # disk full, I/O error, a page gone bad...
                raise self.memory._error(f"cannot write the memory ({exc})") from exc
            return
        try:
            self.conn.execute("COMMIT")
        except sqlite3.DatabaseError as e:
            if self.conn.in_transaction:
                self.conn.execute("ROLLBACK")
            raise self.memory._error(f"cannot write the memory ({e})") from None


def _connect(path: str) -> sqlite3.Connection:
    """An autocommit connection (we issue BEGIN/COMMIT ourselves) with a durable rollback journal."""
    if path != ":memory:":
        p = Path(path)
        if p.is_dir():
            raise MemoryFileError(f"{path}: is a directory, not a memory file")
        try:
            p.parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise MemoryFileError(f"{path}: cannot create its folder ({e.strerror or e})") from None
    try:
        conn = sqlite3.connect(path, isolation_level=None, timeout=10.0)
        conn.execute("PRAGMA synchronous = FULL")
    except sqlite3.DatabaseError as e:
        raise MemoryFileError(f"{path}: not a spatial-teach memory, or unreadable ({e})") from None
    return conn
