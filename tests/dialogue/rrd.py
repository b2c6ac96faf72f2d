"""Reading a recording back with rerun's own reader, for the tests' assertions."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Any

from rerun.chunk import RrdReader


def columns(path: Path) -> dict[str, dict[str, list[Any]]]:
    """entity path -> column name -> all cells in the order they were logged.

    Chunks may be stored out of order, so rows are sorted by their row id (a TUID, which
    grows with logging time).
    """
    rows: dict[str, dict[str, list[tuple[bytes, Any]]]] = defaultdict(lambda: defaultdict(list))
    for chunk in RrdReader(str(path)).stream():
        batch = chunk.to_record_batch()
        ids = batch.column("rerun.controls.RowId").to_pylist()
        for f in batch.schema:
            if (f.metadata or {}).get(b"rerun:kind") == b"data":  # not row ids or timelines (ns timestamps)
                rows[chunk.entity_path][f.name].extend(zip(ids, batch.column(f.name).to_pylist()))
    return {e: {c: [cell for _, cell in sorted(v, key=lambda r: r[0])] for c, v in cs.items()} for e, cs in rows.items()}


def texts(cols: dict[str, dict[str, list[Any]]], entity: str) -> list[str]:
    return [cell[0] for cell in cols.get(entity, {}).get("TextLog:text", [])]


def scalars(cols: dict[str, dict[str, list[Any]]], entity: str) -> list[float]:
    return [cell[0] for cell in cols.get(entity, {}).get("Scalars:scalars", [])]


def blueprint_views(path: Path) -> set[tuple[str, str]]:
    """(view class, origin) of every view in the fullest layout the file holds.

    The recorder sends a new layout each time a relation gets its model panel, and only ever
    adds panels; the reader lists the layouts in no particular order, so take the fullest.
    """
    reader = RrdReader(str(path))
    layouts = []
    for store in reader.blueprints():
        views = set()
        for chunk in reader.stream(store=store):
            batch = chunk.to_record_batch()
            names = batch.schema.names
            if "ViewBlueprint:class_identifier" in names and "ViewBlueprint:space_origin" in names:
                for kind, origin in zip(batch.column("ViewBlueprint:class_identifier").to_pylist(),
                                        batch.column("ViewBlueprint:space_origin").to_pylist()):
                    views.add((kind[0], origin[0]))
        layouts.append(views)
    return max(layouts, key=len, default=set())
