"""The robot's knowledge in words: a learned model described, and which names a new relation may take.

The requests themselves ("what does 'left of' mean?", "undo", ...) are recognised by the NLU
(nlu/requests.py); this module only answers. A learned model is worded here from the numbers
of agent.model.describe, for every output alike: the robot's reply (`describe`), and the rows
that the recording's model panel, `spatial-teach memory show` and the chat's /models show
(`model_rows`, `model_lines`). So the reply and the tables cannot disagree.
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from agent.core.template_files import read_toml
from agent.core.paths import templates_dir
from agent.core.relations import FrameMode, TransferLink
from agent.core.world import Demonstration
from agent.dialogue.replies import render
from agent.model.cylindrical import CylindricalDistribution
from agent.model.describe import ModelInUnits, in_units
from agent.model.transfer import BlendedModel, transfer_of

if TYPE_CHECKING:
    from agent.memory.ports import Memory, StoredDemonstration

# --- the plain-words summary of a learned relation ------------------------------------------------

_OCTANTS = ("right", "right_behind", "behind", "left_behind", "left", "left_front", "front", "right_front")


def direction_words(mu_phi: float, kappa: float, mode: FrameMode) -> str:
    """Where the model puts the target, seen from the references (world frame: +x right, +y behind)."""
    if kappa < FLAT_KAPPA:  # a von Mises this flat has no preferred direction worth naming
        return render("direction_any")
    if mode is FrameMode.ABSOLUTE:
        octant = int(round(mu_phi / (math.pi / 4))) % 8
        return render(f"direction_{_OCTANTS[octant]}")
    a = abs(math.remainder(mu_phi, 2 * math.pi))
    if a < math.pi / 3:
        return render("direction_toward")
    if a > 2 * math.pi / 3:
        return render("direction_away")
    return render("direction_sideways")


CENTRE_RADIUS = 0.5
"""Scaled radius below which the target sits "in the middle" of the references: no direction is named."""
FLAT_KAPPA = 0.5
"""A von Mises concentration below which no direction is named."""


def learned_in_units(memory: Memory, relation: str) -> ModelInUnits | None:
    """The relation's model in centimetres and degrees, measured where it was last taught; None if not
    learned. With a borrowed prior still blended in (transfer on, and no own sample contradicts it),
    what the blend believes, the model the robot places by, and where it came from (`prior_from`)."""
    spec, entry = memory.relations.get(relation), memory.entry(relation)
    dist = memory.distribution(relation)
    if spec is None or entry is None or dist is None or dist.n == 0:
        return None
    demos = memory.demonstrations(relation)
    blend = _blend(memory, relation, demos)
    if blend is not None:
        dist = CylindricalDistribution.weighted(*blend[1], kappa_max=dist.kappa_max)
    m = in_units(spec, dist, demos, memory.config, entry.n_demonstrations)
    return m if m is None or blend is None else replace(m, prior_from=blend[0])


def _blend(memory: Memory, relation: str, demos: list[Demonstration]) -> tuple[str, tuple[np.ndarray, np.ndarray]] | None:
    """(source, (samples, weights)) of the blend, in the frame case of the newest demonstration."""
    model = memory.model(relation) if demos else None
    if not isinstance(model, BlendedModel):
        return None
    blend = model.blend(model.case(demos[-1].task))
    return None if blend is None else (model.prior_link.source, blend)


def borrowed_in_units(memory: Memory, relation: str) -> tuple[TransferLink, ModelInUnits | None] | None:
    """The link and the model in units a relation never shown would borrow (issue 27), measured where
    its source was last taught; None if it would borrow none (transfer off, or nothing to borrow)."""
    spec, model = memory.relations.get(relation), memory.model(relation)
    link = transfer_of(model)
    if spec is None or model is None or link is None:
        return None
    demos = memory.demonstrations(link.source)  # its samples, one per demonstration: their spread is said as an own model's
    return link, in_units(spec, model.distribution, demos, memory.config, len(demos))


def whole(x: float) -> int:
    """x rounded half up, as a person rounds ("2.5 cm" is "about 3 cm")."""
    return int(math.floor(float(x) + 0.5))


def one_decimal(x: float) -> str:
    """x to one decimal, never "-0.0" (a height a hair below the table is on it)."""
    return f"{math.floor(float(x) * 10 + 0.5) / 10 + 0.0:.1f}"


def _said(x: float) -> int:
    """The tables' number (one decimal), rounded as a person would say it: the reply cannot disagree with them."""
    return whole(float(one_decimal(x)))


def describe(m: ModelInUnits) -> str:
    """A short description of a learned relation: typical distance, spread and direction.

    The numbers are the model's, in the frame it was last taught in (agent.model.describe);
    a model whose scaled radius is small puts the target among its references, where a
    direction means little. One demonstration has no spread to speak of.
    """
    ref_kind = render("ref_kind_one" if len(m.where) == 1 else "ref_kind_many")
    distance = _said(m.distance_cm)
    if m.gap:
        text = render("summary_gap", distance=distance)
    else:
        text = render("summary_distance", distance=distance, ref_kind=ref_kind)
    spread = _said(m.distance_spread_cm)
    if not m.one_sample and spread >= 1:  # never "give or take 0 cm"
        text += render("summary_spread", spread=spread)
    if m.on_top:
        text += render("summary_on_top")
    elif m.scaled_radius is None or m.scaled_radius >= CENTRE_RADIUS:
        text += render("summary_direction", direction=direction_words(m.mu_phi, m.kappa, m.frame_mode))
        if m.kappa >= FLAT_KAPPA and not m.one_sample:
            text += render("summary_direction_spread", angle=max(1, _said(m.angular_spread_deg)))
    return text + render("summary_end")


def model_rows(m: ModelInUnits) -> list[tuple[str, str]]:
    """(what, value) rows of a learned model: distance, height, direction and their spreads, in cm and degrees.

    The recording's model panel, `memory show` and /models all show these rows; one
    demonstration shows no spreads (they are its augmentation's noise, or 0).
    """
    def cm(value: float, spread: float) -> str:
        if m.one_sample:
            return render("model_cm", value=one_decimal(value))
        return render("model_cm_spread", value=one_decimal(value), spread=one_decimal(spread))

    ref_kind = render("ref_kind_one" if len(m.where) == 1 else "ref_kind_many")
    distance = render("model_gap") if m.gap else render("model_from_middle", ref_kind=ref_kind)
    zero = "model_direction_absolute" if m.frame_mode is FrameMode.ABSOLUTE else "model_direction_relative"
    if m.kappa < FLAT_KAPPA:
        direction = render("model_no_direction")
    else:
        direction = render("model_degrees", value=whole(m.direction_deg))
    spread = render("model_no_spread") if m.one_sample else render("model_angular_spread_value",
                                                                     spread=one_decimal(m.angular_spread_deg))
    return [
        (distance, cm(m.distance_cm, m.distance_spread_cm)),
        (render("model_bottom"), cm(m.bottom_cm, m.bottom_spread_cm)),
        (render(zero), direction),
        (render("model_angular_spread"), spread),
    ]


def where_taught(m: ModelInUnits) -> str:
    """ "as taught for plate + bowl": the references whose frame measured the numbers."""
    return render("model_where", where=" + ".join(m.where))


def model_lines(m: ModelInUnits) -> list[str]:
    """The rows as indented text lines (`memory show`, /models), after where it was taught."""
    return [render("model_line", text=where_taught(m))] + [render("model_row", what=k, value=v) for k, v in model_rows(m)]


def demonstration_lines(stored: list[StoredDemonstration]) -> list[str]:
    """One line per demonstration (`memory show`, /models): its id, when it was taught, what was said.

    The ids are what `memory forget ID` takes; the lines are indented less than the model's
    rows, so that they read as a list of their own.
    """
    return [render("model_demonstration", id=d.id, when=_when(d.added_at),
                   said=render("model_demonstration_said", command=d.command) if d.command else "")
            for d in stored]


def _when(iso: str) -> str:
    """ "2026-12-24 22:50 UTC" from the stored ISO time (seconds and offset are noise in a listing)."""
    date, _, time = iso.partition("T")
    return f"{date} {time[:5]} UTC" if time[:5] and iso.endswith(("+00:00", "Z")) else iso


def unfit_relation_name(phrase: str, path: Path | None = None) -> bool:
    """True if `phrase` cannot name a new relation: it has a placing verb or only function words.

    Such a name would be stored for good and change how the NLU reads ordinary commands.
    """
    words = " ".join(phrase.lower().strip().strip("?!.,;: ").split()).split()
    verbs, function_words = _name_words(path or templates_dir() / "meta.toml")
    return any(w in verbs for w in words) or all(w in function_words for w in words)


@lru_cache(maxsize=4)
def _name_words(path: Path) -> tuple[frozenset[str], frozenset[str]]:
    data = read_toml(path).get("new_relation", {})

    def words_of(name: str) -> set[str]:
        lines = (path.parent / name).read_text(encoding="utf-8").splitlines()
        return {w for line in lines if line.strip() and not line.startswith("#") for w in line.lower().split()}

    return frozenset(words_of("verbs.txt")), frozenset(data.get("function_words", [])) | words_of("fillers.txt")
