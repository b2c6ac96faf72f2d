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
import re
import sqlite3
from dataclasses import asdict, replace
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable, Sequence
from urllib.parse import quote

import numpy as np

from agent.model.cylindrical import CylindricalDistribution
from agent.core.errors import FormatError, MemoryFileError
from agent.core.formats import dump_demonstration, load_json, parse_demonstration
from agent.model.frame import FrameConfig
from agent.core.planning import PlanningConfig
from agent.model.learning import LearnedModel, ModelConfig, add_sample, demonstration_coords, stream_of
from agent.model.predictive import PriorConfig
from agent.memory.ports import Forgotten as Forgotten  # defined with the port, read from here too
from agent.memory.ports import RelationEntry as RelationEntry
from agent.memory.ports import StoredDemonstration
from agent.model.robust import RobustConfig
from agent.core.relations import DEFAULT_RELATIONS, RelationRegistry, RelationSpec, transfer_sources
from agent.model.transfer import blended_model, transferred_model
from agent.core.world import Demonstration

logger = logging.getLogger(__name__)

APPLICATION_ID = 0x53544D45  # "STME": marks the SQLite file as ours (PRAGMA application_id)
FORMAT = "spatial-teach memory"
SCHEMA_VERSION = 1
MODES = ("incremental", "batch")
_KEPT = "kept_forgets"
"""meta key: what `memory forget` deleted, newest last, for `memory undo` (JSON)."""
_LIKES = "transfer_likes"
"""meta key: relations taught as like another ("'next to' is like 'close to'"), {relation: source} (JSON)."""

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



def _utc_now() -> datetime:
    return datetime.now(timezone.utc)


class LongTermMemory:
    """Samples and relation models in one SQLite file (or ":memory:"), one transaction per update.

    mode "incremental" computes the new model from the stored model and the new sample only;
    "batch" refits from every stored sample. Both give the same model (up to rounding).
    """

    def __init__(self, path: str | Path, *, mode: str = "incremental", config: ModelConfig = ModelConfig(),
                 clock: Callable[[], datetime] = _utc_now, read_only: bool = False, transfer: bool = False) -> None:
        """Open (or create) a memory; `read_only` opens an existing file for inspection and never writes.

        `transfer`: a relation without demonstrations of its own is modelled from a related one
        it has been shown (agent.model.transfer); off, `model` is None for it, as before.

        A read-only memory of an empty (0-byte) file reads as a memory that learned nothing.
        """
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        self.path = str(path)
        self.mode = mode
        self.config = config
        self.read_only = False  # until opened: an empty read-only file gets an empty in-memory schema
        self.transfer = transfer
        self.config_known = True
        """Are the models read under the settings they were fitted with? False only for a read-only
        file whose stored settings this version cannot read (then `config` is the caller's guess)."""
        self._clock = clock
        self._conn = _connect(self.path, read_only)
        self.relations = RelationRegistry(DEFAULT_RELATIONS)
        self._data_version: int | None = None
        try:
            if read_only and self._header() == (0, set()):
                self._conn.close()  # nothing stored yet: read an empty schema, leave the file as it is
                self._conn = _connect(":memory:", False)
            self._check_or_create()
            self._sync()
            if not read_only:
                self._adopt_config()
            else:  # never refitted: its models are read in the units they were fitted in
                stored = self._stored_config()
                self.config, self.config_known = stored or self.config, stored is not None
            self.read_only = read_only
        except Exception:
            self._conn.close()
            raise

    def _sync(self) -> None:
        """Notice changes committed by another process (PRAGMA data_version) and reload the relations.

        The registry object is updated in place; the understander keeps its own copy and is told of
        changes through Understander.set_relations.
        """
        version = int(self._query("PRAGMA data_version").fetchone()[0])
        if version == self._data_version:
            return
        specs = [*DEFAULT_RELATIONS]
        for (spec_json,) in self._query("SELECT spec FROM relations ORDER BY rowid").fetchall():
            specs.append(self._parse_spec(spec_json))
        if list(self.relations) != specs:
            self.relations.reset(specs)
        self._data_version = version

    # --- opening ------------------------------------------------------------------------------

    def _header(self) -> tuple[int, set[str]]:
        try:
            app_id = self._conn.execute("PRAGMA application_id").fetchone()[0]
            tables = {r[0] for r in self._conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        except sqlite3.DatabaseError as e:
            raise _file_error(self.path, e, "not a spatial-teach memory (not an SQLite database: {})") from None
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
                ("model_config", _config_json(self.config)),
                ("created_at", self._clock().isoformat(timespec="seconds")),
            ])
            self._conn.execute(f"PRAGMA application_id = {APPLICATION_ID}")
            self._conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
        return True

    def _adopt_config(self) -> None:
        """Models learned under another ModelConfig are refitted from their samples, in one transaction."""
        wanted = _config_json(self.config)
        if self._stored_config_json() == wanted:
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

    def _stored_config(self) -> ModelConfig | None:
        """The ModelConfig the stored models were fitted under; None if the file names none this version reads."""
        stored = self._stored_config_json()
        if stored is None:
            return None
        try:
            d = json.loads(stored)
            prior, planning, robust = d.pop("prior", None), d.pop("planning", None), d.pop("robust", None)
            frame = d.pop("frame")
            shares = tuple((str(rel), float(share)) for rel, share in frame.get("contact_shares", ()))
            frame |= {"stacking": tuple(frame.get("stacking", ())), "contact_shares": shares}
            d["one_sided"] = tuple(str(rel) for rel in d.get("one_sided", ()))
            config = ModelConfig(frame=FrameConfig(**frame),
                                 prior=None if prior is None else PriorConfig(**prior),
                                 planning=None if planning is None else PlanningConfig(**planning),
                                 robust=None if robust is None else RobustConfig(**robust), **d)
        except (ValueError, TypeError, KeyError, AttributeError):
            return None
        return config if _config_json(config) == stored else None

    def _stored_config_json(self) -> str | None:
        (stored,) = self._query("SELECT value FROM meta WHERE key = 'model_config'").fetchone() or (None,)
        return None if stored is None else str(stored)

    # --- prior knowledge ------------------------------------------------------------------------

    def add_relation(self, spec: RelationSpec) -> None:
        """Learn a new relation name at run time (persisted); re-adding the same spec is a no-op."""
        RelationRegistry([spec])  # validates the id before anything is written
        with self._transaction():
            known = self.relations.get(spec.id)
            if known is not None:
                if known != spec:
                    raise ValueError(f"relation '{spec.id}' already exists with a different definition")
                return
            self._conn.execute("INSERT INTO relations VALUES (?, ?)", (spec.id, json.dumps(spec.to_dict())))
        self.relations.add(spec)

    # --- reading ----------------------------------------------------------------------------------

    def distribution(self, relation_id: str) -> CylindricalDistribution | None:
        self._sync()
        row = self._query("SELECT params FROM models WHERE relation = ?", (relation_id,)).fetchone()
        return None if row is None else self._parse_params(row[0])

    def model(self, relation_id: str) -> LearnedModel | None:
        """The current model of a relation as a PlacementModel; None if it has none (or is unknown)."""
        self._sync()
        spec = self.relations.get(relation_id)
        if spec is None:
            return None
        dist = self.distribution(relation_id)
        if dist is None:
            return self._transferred(spec) if self.transfer else None
        samples = None
        blend = self.transfer and self.config.prior is not None  # the borrowed model stays as a prior
        if self.config.robust is not None or blend:  # it weighs the samples against each other (agent.model.robust)
            rows = self._query("SELECT r, phi, h FROM samples WHERE relation = ? ORDER BY seq", (relation_id,))
            samples = np.array(rows.fetchall(), float).reshape(-1, 3)
        own = LearnedModel(dist, spec, self.config, samples)
        return blended_model(own, self._transferred(spec)) if blend else own

    def _transferred(self, spec: RelationSpec) -> LearnedModel | None:
        """The relation's model borrowed from the first related relation that has demonstrations, if any."""
        for link in transfer_sources(spec.id, self.likes()):
            source = self.relations.get(link.source)
            demos = self.demonstrations(link.source) if source is not None else []
            if source is not None and demos:
                return transferred_model(link, demos, source, spec, self.config)
        return None

    def likes(self) -> dict[str, str]:
        """The relations taught as like another, {relation: source}."""
        (text,) = self._query("SELECT value FROM meta WHERE key = ?", (_LIKES,)).fetchone() or ("{}",)
        try:
            likes = json.loads(text)
        except ValueError:
            raise self._error(f"meta {_LIKES} is not JSON") from None
        if not (isinstance(likes, dict) and all(isinstance(k, str) and isinstance(v, str) for k, v in likes.items())):
            raise self._error(f"meta {_LIKES} is not an object of relation ids")
        return likes

    def add_like(self, relation_id: str, source_id: str) -> None:
        """Remember that `relation_id` is like `source_id` (persisted): it borrows its model while it has none."""
        for rid in (relation_id, source_id):
            if rid not in self.relations:
                raise ValueError(f"unknown relation {rid!r}")
        if relation_id == source_id:
            raise ValueError("a relation cannot be like itself")
        with self._transaction():
            likes = self.likes() | {relation_id: source_id}
            self._conn.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (_LIKES, json.dumps(likes, sort_keys=True)))

    def entry(self, relation_id: str) -> RelationEntry | None:
        """Prior knowledge plus the learned state of a relation; None for an unknown relation."""
        self._sync()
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
        self._sync()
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
        """Store a demonstration under its own id and update its relation's model, in one transaction."""
        return self._store(demo, allocate=False)[1]

    def add_taught(self, demo: Demonstration) -> tuple[Demonstration, RelationEntry]:
        """Store a demonstration taught in conversation under the next free id `<relation>-<NNN>`.

        The id is allocated in the same transaction as the insert (whatever `demo.id` says), so
        two processes teaching at once never collide; the cost does not grow with the memory.
        """
        return self._store(demo, allocate=True)

    def _next_id(self, relation: str) -> str:
        """<relation>-<NNN> after the newest of the relation (inside a transaction; index lookups only)."""
        row = self._query("SELECT id FROM samples WHERE relation = ? ORDER BY seq DESC LIMIT 1", (relation,)).fetchone()
        m = re.fullmatch(rf"{re.escape(relation)}-(\d{{1,9}})", row[0]) if row else None
        if m:
            k = int(m.group(1)) + 1
        else:
            k = int(self._query("SELECT COUNT(*) FROM samples WHERE relation = ?", (relation,)).fetchone()[0]) + 1
        while self._query("SELECT 1 FROM samples WHERE id = ?", (f"{relation}-{k:03d}",)).fetchone():
            k += 1
        return f"{relation}-{k:03d}"

    def _store(self, demo: Demonstration, allocate: bool) -> tuple[Demonstration, RelationEntry]:
        if self.read_only:
            raise self._error("opened read-only; nothing can be stored")
        now = self._clock().isoformat(timespec="seconds")
        with self._transaction():
            spec = self.relations.get(demo.relation)
            if spec is None:
                message = (f"unknown relation '{demo.relation}' (another session may have reset the memory): "
                           "add it with add_relation first")
                # Taught in conversation, the relation came from this memory's registry a moment ago: the
                # file changed under us, a failure of the store. Given by a caller, it may just be wrong.
                raise MemoryFileError(message) if allocate else ValueError(message)
            if allocate:
                demo = replace(demo, id=self._next_id(demo.relation))
            # Learn from the demonstration exactly as stored (formats.md rounding), so that a later
            # batch refit from the stored samples reproduces this update.
            stored = dump_demonstration(demo)
            demo = parse_demonstration(stored, relations=self.relations, trusted=True)
            x = demonstration_coords(demo, spec, self.config)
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
        return demo, entry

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

    def newest(self) -> Demonstration | None:
        """The newest demonstration of any relation, what `undo_last()` would remove; None if there is none."""
        self._sync()
        row = self._query("SELECT demonstration FROM samples ORDER BY seq DESC LIMIT 1").fetchone()
        return None if row is None else self._parse_demo(row[0])

    def remove(self, demo_id: str, expected: Demonstration | None = None) -> Demonstration | None:
        """Remove one demonstration by id and refit its relation exactly; None if it is not stored
        (another session may have removed it) or, given `expected`, if what is stored under that id
        now is another demonstration (ids are reused after an undo or a reset)."""
        with self._transaction():
            row = self._query("SELECT seq, relation, demonstration FROM samples WHERE id = ?", (demo_id,)).fetchone()
            if row is None or (expected is not None and self._parse_demo(row[2]) != expected):
                return None
            self._conn.execute("DELETE FROM samples WHERE seq = ?", (row[0],))
            self._refit(row[1])
        return self._parse_demo(row[2])

    def forget(self, relation_id: str) -> int:
        """Drop a relation's samples and model (its prior knowledge stays); the number of demonstrations dropped."""
        return len(self.forget_returning(relation_id).demonstrations)

    def forget_returning(self, relation_id: str) -> Forgotten:
        """As `forget`, and return what was deleted, so that an undo can `restore` it."""
        with self._transaction():
            rows = tuple(self._query("SELECT seq, id, relation, demonstration, r, phi, h, added_at FROM samples "
                                     "WHERE relation = ? ORDER BY seq", (relation_id,)).fetchall())
            model = self._query("SELECT relation, params, n_demonstrations, updated_at, last_demo_id FROM models "
                                "WHERE relation = ?", (relation_id,)).fetchone()
            self._conn.execute("DELETE FROM samples WHERE relation = ?", (relation_id,))
            self._conn.execute("DELETE FROM models WHERE relation = ?", (relation_id,))
        return Forgotten(relation_id, tuple(self._parse_demo(r[3]) for r in rows), rows,
                         None if model is None else tuple(model))

    def forget_demonstrations(self, ids: Sequence[str], *, keep: bool = False) -> Forgotten:
        """Drop these demonstrations (all of one relation) and refit it exactly from the rest, in
        one transaction; what was deleted comes back for `restore`.

        ValueError, nothing changed, for no ids, an id not stored, or ids of several relations.
        When none of the relation's demonstrations remain its model is dropped too (and kept in
        the Forgotten, so a restore gives back its very bits). `keep` also keeps what was deleted
        in the file itself, in the same transaction, for `restore_kept` (the command line's
        `memory forget` and `memory undo`, which run in separate processes).
        """
        wanted = list(dict.fromkeys(ids))
        if not wanted:
            raise ValueError("no demonstration named to forget")
        with self._transaction():
            rows = []
            for demo_id in wanted:
                row = self._query("SELECT seq, id, relation, demonstration, r, phi, h, added_at FROM samples "
                                  "WHERE id = ?", (demo_id,)).fetchone()
                if row is None:
                    raise ValueError(f"no demonstration with id '{demo_id}' in memory")
                rows.append(tuple(row))
            relations = sorted({r[2] for r in rows})
            if len(relations) > 1:
                raise ValueError(f"the demonstrations to forget are of several relations ({', '.join(relations)})")
            relation = relations[0]
            model = self._query("SELECT relation, params, n_demonstrations, updated_at, last_demo_id FROM models "
                                "WHERE relation = ?", (relation,)).fetchone()
            self._conn.executemany("DELETE FROM samples WHERE seq = ?", [(r[0],) for r in rows])
            left = self._query("SELECT COUNT(*) FROM samples WHERE relation = ?", (relation,)).fetchone()[0]
            self._refit(relation)
            rows.sort()
            forgotten = Forgotten(relation, tuple(self._parse_demo(r[3]) for r in rows), tuple(rows),
                                  None if left or model is None else tuple(model))
            if keep:
                kept = self._kept()
                kept.append({"relation": relation, "rows": [list(r) for r in rows], "model": forgotten.model and list(forgotten.model)})
                self._conn.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (_KEPT, json.dumps(kept)))
        return forgotten

    def restore_kept(self) -> Forgotten | None:
        """Put back what the newest `forget_demonstrations(..., keep=True)` deleted, in one transaction;
        None if nothing is kept. Refused as `restore` is (ValueError, nothing changed)."""
        with self._transaction():
            kept = self._kept()
            if not kept:
                return None
            last = kept.pop()
            rows = tuple(tuple(r) for r in last["rows"])
            forgotten = Forgotten(last["relation"], tuple(self._parse_demo(r[3]) for r in rows), rows,
                                  None if last["model"] is None else tuple(last["model"]))
            self._restore(forgotten)
            self._conn.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (_KEPT, json.dumps(kept)))
        return forgotten

    def _kept(self) -> list[dict[str, Any]]:
        """The stack of forgets kept for `restore_kept` (inside a transaction)."""
        (text,) = self._query("SELECT value FROM meta WHERE key = ?", (_KEPT,)).fetchone() or ("[]",)
        try:
            kept = json.loads(text)
        except ValueError:
            raise self._error("the kept forgets are corrupt") from None
        if not isinstance(kept, list):
            raise self._error("the kept forgets are corrupt")
        return kept

    def restore(self, forgotten: Forgotten) -> None:
        """Put back exactly what `forget_returning` or `forget_demonstrations` deleted, in one transaction.

        The rows go back under their own ids and sequence numbers, so the demonstrations are in
        the order they were given. A whole relation forgotten gets its very model back, and is
        refused (ValueError, nothing changed) if the relation was taught again since, so a restore
        never mixes two histories; some of a relation's demonstrations forgotten are put back
        among the rest, and the relation is refitted from them all. Refused too if the relation
        is unknown now or an id is in use again.
        """
        with self._transaction():
            self._restore(forgotten)

    def _restore(self, forgotten: Forgotten) -> None:
        """`restore`, inside a transaction."""
        if forgotten.relation not in self.relations:
            raise ValueError(f"cannot restore '{forgotten.relation}': the relation is no longer known")
        taught = self._query("SELECT COUNT(*) FROM samples WHERE relation = ?", (forgotten.relation,)).fetchone()[0]
        if taught and forgotten.model is not None:
            raise ValueError(f"cannot restore '{forgotten.relation}': it was taught again since it was forgotten")
        try:
            self._conn.executemany("INSERT INTO samples (seq, id, relation, demonstration, r, phi, h, added_at) "
                                   "VALUES (?, ?, ?, ?, ?, ?, ?, ?)", forgotten.rows)
        except sqlite3.IntegrityError:
            raise ValueError(f"cannot restore '{forgotten.relation}': one of its ids is in use again") from None
        if forgotten.model is not None:
            self._conn.execute("INSERT OR REPLACE INTO models VALUES (?, ?, ?, ?, ?)", forgotten.model)
        else:
            self._refit(forgotten.relation)

    def stored(self, relation_id: str) -> list[StoredDemonstration]:
        """A relation's demonstrations, oldest first: id, when stored, what the person said."""
        self._sync()
        rows = self._query("SELECT id, added_at, demonstration FROM samples WHERE relation = ? ORDER BY seq",
                           (relation_id,)).fetchall()
        return [StoredDemonstration(str(i), str(at), _command_of(d)) for i, at, d in rows]

    def reset(self) -> None:
        """Forget everything learned: samples, models and relations taught at run time."""
        with self._transaction():
            for table in ("samples", "models", "relations"):
                self._conn.execute(f"DELETE FROM {table}")
            self._conn.execute("DELETE FROM meta WHERE key IN (?, ?)", (_KEPT, _LIKES))
        self.relations.reset(DEFAULT_RELATIONS)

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
            raise _file_error(self.path, e, "cannot read the memory ({})") from None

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
            # Rows were checked when stored: the schema is skipped, the type errors of a row
            # changed behind our back are caught here.
            return parse_demonstration(load_json(text), relations=self.relations, trusted=True)
        except (ValueError, FormatError, KeyError, TypeError, AttributeError) as e:
            raise self._error(f"a stored demonstration is corrupt ({e})") from None


class _Transaction:
    """BEGIN IMMEDIATE ... COMMIT, or ROLLBACK on any error: all of an update or none of it."""

    def __init__(self, memory: LongTermMemory) -> None:
        self.memory = memory
        self.conn = memory._conn

    def __enter__(self) -> None:
        if self.memory.read_only:
            raise self.memory._error("opened read-only; nothing can be changed")
        try:
            self.conn.execute("BEGIN IMMEDIATE")
        except sqlite3.DatabaseError as e:
            raise self.memory._error(f"cannot write the memory ({e})") from None
        if self.memory._data_version is None:
            return  # still opening: nothing to notice yet
        try:
            self.memory._sync()  # what another process committed before we took the lock
        except BaseException:
            self.conn.execute("ROLLBACK")
            raise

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


def _command_of(demo_json: str) -> str | None:
    """The `command` of a stored demonstration's JSON (a listing needs no full parse)."""
    try:
        command = json.loads(demo_json).get("command")
    except (ValueError, AttributeError):
        return None
    return command if isinstance(command, str) else None


def _config_json(config: ModelConfig) -> str:
    """How a ModelConfig is stored (meta 'model_config'), and compared with the one a memory is opened with.

    A frame without contact shares, and a config without one-sided radii, are stored without those
    fields, as before they existed, so that the files learned then still name their configuration."""
    d = asdict(config)
    if not d["frame"]["contact_shares"]:
        del d["frame"]["contact_shares"]
    if not d["one_sided"] and not d["one_sided_shift"] and d["one_sided_closed"] == 1.0:
        del d["one_sided"], d["one_sided_shift"], d["one_sided_closed"]
    return json.dumps(d, sort_keys=True)


LOCK_WAIT = 10.0
"""Seconds to wait for a memory another program holds locked before saying it is locked."""


def _connect(path: str, read_only: bool) -> sqlite3.Connection:
    """An autocommit connection (we issue BEGIN/COMMIT ourselves) with a durable rollback journal.

    Never creates folders: a memory path in a folder that does not exist is a typo far more
    often than a wish (app.compose creates the default folder).
    """
    target, uri = path, False
    if path != ":memory:":
        p = Path(path)
        # A path the person gave is a plain path, even "file:x?mode=memory": this SQLite reads any name
        # that starts with "file:" as a URI, so a relative one is given with its "./".
        target = path if p.is_absolute() else f"./{path}"
        if p.is_dir():
            raise MemoryFileError(f"{path}: is a directory, not a memory file")
        if not p.parent.is_dir():
            raise MemoryFileError(f"{path}: its folder {p.parent} does not exist; create it or choose another path")
        if p.exists() and not p.is_file():  # a pipe or a device: SQLite's open would hang or read garbage
            raise MemoryFileError(f"{path}: not a regular file, so not a memory file")
        if read_only:
            if not p.exists():
                raise MemoryFileError(f"{path}: no such memory file")
            target, uri = f"file:{quote(str(p.resolve()))}?mode=ro", True
    try:
        # check_same_thread=False: with the cue optional the end of a demonstration is seen, and
        # learned, on the tracker's thread (app.watch); the session's lock keeps one thread at a time.
        conn = sqlite3.connect(target, isolation_level=None, timeout=LOCK_WAIT, uri=uri, check_same_thread=False)
        if not read_only:
            conn.execute("PRAGMA synchronous = FULL")
    except sqlite3.DatabaseError as e:
        raise _file_error(path, e, "not a spatial-teach memory, or unreadable ({})") from None
    return conn


def _file_error(path: str, e: sqlite3.DatabaseError, message: str) -> MemoryFileError:
    """`message` (with the error for {}), except that a lock held past LOCK_WAIT by another program is said as such."""
    if isinstance(e, sqlite3.OperationalError) and "locked" in str(e):
        return MemoryFileError(f"{path}: locked by another program (waited {LOCK_WAIT:g} s); try again when it is done")
    return MemoryFileError(f"{path}: {message.format(e)}")
