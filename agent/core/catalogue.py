"""The object catalogue: prior knowledge of everyday table objects (paper §3.2, eq. object-info).

Scene files may omit shape, size and colour for catalogue objects (formats.md); the
language front end uses the aliases to ground what people call things ("milk carton").
"""

from __future__ import annotations

from dataclasses import dataclass

from agent.core.world import Vec3


@dataclass(frozen=True)
class CatalogueEntry:
    name: str
    shape: str
    size: Vec3
    color: Vec3
    aliases: tuple[str, ...] = ()


CATALOGUE: dict[str, CatalogueEntry] = {
    e.name: e
    for e in (
        CatalogueEntry("cup", "cylinder", (0.08, 0.08, 0.10), (0.8, 0.2, 0.2), ("mug", "coffee cup", "teacup")),
        CatalogueEntry("plate", "cylinder", (0.24, 0.24, 0.02), (0.92, 0.92, 0.88), ("dish", "dinner plate")),
        CatalogueEntry("milk", "box", (0.07, 0.07, 0.20), (0.95, 0.95, 1.0), ("milk carton", "milk box", "carton of milk")),
        CatalogueEntry("bowl", "cylinder", (0.15, 0.15, 0.06), (0.9, 0.7, 0.3), ("cereal bowl", "soup bowl")),
        CatalogueEntry("fork", "box", (0.03, 0.18, 0.015), (0.7, 0.7, 0.75), ()),
        CatalogueEntry("spoon", "box", (0.035, 0.16, 0.015), (0.75, 0.75, 0.7), ("teaspoon", "tablespoon")),
        CatalogueEntry("knife", "box", (0.025, 0.21, 0.015), (0.6, 0.6, 0.65), ("butter knife",)),
        CatalogueEntry("tea", "box", (0.12, 0.07, 0.07), (0.2, 0.6, 0.3), ("tea box", "box of tea", "tea packet")),
        CatalogueEntry("bottle", "cylinder", (0.07, 0.07, 0.24), (0.2, 0.4, 0.8), ("water bottle", "flask")),
        CatalogueEntry("juice", "box", (0.08, 0.06, 0.18), (1.0, 0.6, 0.1), ("juice box", "orange juice", "juice carton")),
        CatalogueEntry("cereal box", "box", (0.19, 0.07, 0.26), (0.9, 0.8, 0.2), ("cereal", "cereals", "cornflakes")),
        CatalogueEntry("sponge", "box", (0.10, 0.07, 0.03), (1.0, 0.9, 0.2), ("scrubber",)),
        CatalogueEntry("glass", "cylinder", (0.07, 0.07, 0.12), (0.7, 0.85, 0.9), ("drinking glass", "tumbler")),
        CatalogueEntry("can", "cylinder", (0.066, 0.066, 0.12), (0.8, 0.1, 0.1), ("soda can", "coke", "tin")),
        CatalogueEntry("tray", "box", (0.30, 0.22, 0.02), (0.5, 0.35, 0.2), ("serving tray",)),
        CatalogueEntry("book", "box", (0.15, 0.21, 0.03), (0.2, 0.3, 0.6), ("notebook",)),
        CatalogueEntry("apple", "sphere", (0.075, 0.075, 0.075), (0.8, 0.1, 0.15), ()),
        CatalogueEntry("orange", "sphere", (0.08, 0.08, 0.08), (1.0, 0.55, 0.0), ()),
        CatalogueEntry("banana", "box", (0.18, 0.04, 0.04), (1.0, 0.9, 0.3), ()),
        CatalogueEntry("jar", "cylinder", (0.08, 0.08, 0.11), (0.6, 0.3, 0.1), ("honey jar", "jam jar", "jam", "honey")),
        CatalogueEntry("napkin", "box", (0.15, 0.15, 0.005), (0.95, 0.95, 0.95), ("serviette",)),
        CatalogueEntry("salt", "cylinder", (0.04, 0.04, 0.09), (0.95, 0.95, 0.95), ("salt shaker",)),
        CatalogueEntry("pepper", "cylinder", (0.04, 0.04, 0.09), (0.15, 0.15, 0.15), ("pepper shaker", "pepper mill")),
        CatalogueEntry("kettle", "cylinder", (0.16, 0.16, 0.20), (0.3, 0.3, 0.3), ("electric kettle", "water kettle")),
    )
}


def lookup(name: str) -> CatalogueEntry | None:
    """The entry for a canonical name or an alias (case-insensitive)."""
    key = " ".join(name.lower().split())
    if key in CATALOGUE:
        return CATALOGUE[key]
    for e in CATALOGUE.values():
        if key in e.aliases:
            return e
    return None
