"""The robot's knowledge in words: a learned model described, and which names a new relation may take.

The requests themselves ("what does 'left of' mean?", "undo", ...) are recognised by the NLU
(nlu/requests.py); this module only answers. The plain-words summary is pure arithmetic over
the stored demonstrations and the learned distribution.
"""

from __future__ import annotations

import math
import tomllib
from functools import lru_cache
from pathlib import Path
from typing import Sequence

import numpy as np

from agent.core.paths import templates_dir
from agent.core.relations import FrameMode, RelationSpec
from agent.dialogue.replies import render
from agent.core.world import Demonstration, references_aabb

# --- the plain-words summary of a learned relation ------------------------------------------------

_OCTANTS = ("right", "right_behind", "behind", "left_behind", "left", "left_front", "front", "right_front")


def direction_words(mu_phi: float, kappa: float, mode: FrameMode) -> str:
    """Where the model puts the target, seen from the references (world frame: +x right, +y behind)."""
    if kappa < 0.5:  # a von Mises this flat has no preferred direction worth naming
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


def angular_spread_degrees(kappa: float) -> float:
    """Circular standard deviation sqrt(-2 ln A(kappa)) of a von Mises, in degrees (Mardia & Jupp 2000)."""
    from scipy import special  # imported when first needed: scipy.special costs ~0.5 s at start-up

    rbar = float(special.i1e(kappa) / special.i0e(kappa)) if kappa > 0 else 0.0
    if rbar <= 0.0:
        return 180.0
    return math.degrees(math.sqrt(max(-2.0 * math.log(rbar), 0.0)))


CENTRE_RADIUS = 0.5
"""Scaled radius below which the target sits "in the middle" of the references: no direction is named."""


def describe(spec: RelationSpec, demos: Sequence[Demonstration], mu_phi: float | None, kappa: float | None,
             r_mean: float | None = None) -> str:
    """A short description of a learned relation: typical distance, spread and direction.

    Distances are measured in metres on the demonstrations (what a person can picture); the
    direction and its spread come from the model's von Mises (mu_phi, kappa). A model whose
    scaled radius is small puts the target among its references, where a direction means little.
    """
    if not demos:
        return ""
    dists, on_top = [], []
    for d in demos:
        lo, hi = references_aabb(d.scene, d.references)
        centre = (lo + hi) / 2.0
        final = d.target_final_position
        dists.append(float(np.hypot(*(final[:2] - centre[:2]))))
        half_height = d.scene.get(d.target).size[2] / 2.0
        on_top.append(final[2] - half_height >= hi[2] - 0.01)
    text = render("summary_distance", distance=round(100 * float(np.median(dists))),
                  ref_kind=render("ref_kind_one" if len(demos[0].references) == 1 else "ref_kind_many"))
    spread = round(100 * float(np.std(dists)))
    if spread >= 1:  # never "give or take 0 cm"
        text += render("summary_spread", spread=spread)
    if all(on_top):
        text += render("summary_on_top")
    elif mu_phi is not None and kappa is not None and (r_mean is None or r_mean >= CENTRE_RADIUS):
        text += render("summary_direction", direction=direction_words(mu_phi, kappa, spec.frame_mode))
        if kappa >= 0.5:
            text += render("summary_direction_spread", angle=max(1, round(angular_spread_degrees(kappa))))
    return text + render("summary_end")


def unfit_relation_name(phrase: str, path: Path | None = None) -> bool:
    """True if `phrase` cannot name a new relation: it has a placing verb or only function words.

    Such a name would be stored for good and change how the NLU reads ordinary commands.
    """
    words = " ".join(phrase.lower().strip().strip("?!.,;: ").split()).split()
    verbs, function_words = _name_words(path or templates_dir() / "meta.toml")
    return any(w in verbs for w in words) or all(w in function_words for w in words)


@lru_cache(maxsize=4)
def _name_words(path: Path) -> tuple[frozenset[str], frozenset[str]]:
    with open(path, "rb") as f:
        data = tomllib.load(f).get("new_relation", {})

    def words_of(name: str) -> set[str]:
        lines = (path.parent / name).read_text(encoding="utf-8").splitlines()
        return {w for line in lines if line.strip() and not line.startswith("#") for w in line.lower().split()}

    return frozenset(words_of("verbs.txt")), frozenset(data.get("function_words", [])) | words_of("fillers.txt")
