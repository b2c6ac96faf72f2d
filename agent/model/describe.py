"""A learned model in a person's units: centimetres and degrees, measured where it was taught.

The model lives in coordinates scaled by its references (agent.model.frame), and each learner
scales them differently: the "paper" frame's radius is in half the references' diagonal, the
size-aware ("default") frame's radius is a gap in metres for one reference and a multiple of
the references' spread for several. So the numbers are turned back into centimetres with the
frame of the relation's newest demonstration ("as taught for plate + bowl"). This is the one
place that does it; every output (the robot's reply, `memory show`, the chat's /models, the
recording) words these numbers (agent.dialogue.meta), so they cannot disagree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from agent.core.relations import FrameMode, RelationSpec
from agent.core.world import Demonstration, references_aabb
from agent.model.cylindrical import CylindricalDistribution
from agent.model.frame import frame_for
from agent.model.learning import ModelConfig, scaled_radius

ON_TOP_TOLERANCE = 0.01
"""Metres: a target whose bottom is this close to the references' top (or above) rests on them."""


@dataclass(frozen=True)
class ModelInUnits:
    """What one relation's model says, in the units a person pictures (distances in cm, angles in degrees)."""

    relation: str
    demonstrations: int
    where: tuple[str, ...]
    """The references of the newest demonstration, whose frame turned the model into centimetres."""
    gap: bool
    """The distance is the gap between the objects (a size-aware one-reference frame); otherwise
    it is measured from the middle of the references."""
    distance_cm: float
    distance_spread_cm: float
    bottom_cm: float
    """The target's bottom above the references' base (0: on the table beside them)."""
    bottom_spread_cm: float
    on_top: bool
    """The target's bottom is at (or above) the references' top: it rests on them."""
    direction_deg: float
    """The mean direction in [-180, 180]: from the robot's right (90 = away from the robot) for an
    absolute relation, else from the direction towards where the target started."""
    angular_spread_deg: float
    """The von Mises concentration as the circular standard deviation (180: no direction)."""
    mu_phi: float
    kappa: float
    frame_mode: FrameMode
    scaled_radius: float | None
    """The mean radius in units of the references' size (None for a gap in metres): below
    about half of it the target sits among the references, where a direction means little."""
    prior_from: str | None = None
    """The relation whose borrowed samples are blended in (issue 27), described with the own ones;
    None: the relation's own samples alone."""

    @property
    def one_sample(self) -> bool:
        """Learned from one demonstration: its spreads say nothing yet (augmentation noise or 0)."""
        return self.demonstrations < 2


def in_units(spec: RelationSpec, distribution: CylindricalDistribution, demonstrations: Sequence[Demonstration],
             config: ModelConfig, n_demonstrations: int | None = None) -> ModelInUnits | None:
    """The model of `spec` in centimetres and degrees, in the frame of its newest demonstration.

    `config` must be the one the model was fitted under (it fixes the radius's units); None if
    there is nothing learned or no demonstration to measure in.
    """
    if distribution.n == 0 or not demonstrations:
        return None
    demo = demonstrations[-1]
    try:
        frame = frame_for(demo.task, spec, config.frame)
    except (KeyError, ValueError):  # the newest demonstration's references are not in its scene
        return None
    r_mean, h_mean = (float(v) for v in distribution.mean)
    if frame.contact is not None and frame.contact_share != 1.0:  # say the gap, as for the other gap frames
        r_mean -= (1.0 - frame.contact_share) * float(frame.contact(np.array([distribution.mu_phi + frame.azimuth_offset]))[0])
    r_std, h_std = (math.sqrt(max(float(v), 0.0)) for v in distribution.cov.diagonal())
    t_lo, t_hi = demo.scene.get(demo.target).aabb()
    # h measures the target's centre (paper frame) or its bottom (size-aware frame, lift = half height).
    bottom = h_mean * frame.height_scale + frame.lift - float(t_hi[2] - t_lo[2]) / 2.0
    lo, hi = references_aabb(demo.scene, demo.references)
    return ModelInUnits(
        relation=spec.id,
        demonstrations=len(demonstrations) if n_demonstrations is None else n_demonstrations,
        where=tuple(demo.references),
        gap=frame.contact is not None,
        distance_cm=100.0 * r_mean * frame.radius_scale,
        distance_spread_cm=100.0 * r_std * frame.radius_scale,
        bottom_cm=100.0 * bottom,
        bottom_spread_cm=100.0 * h_std * frame.height_scale,
        on_top=bottom >= float(hi[2] - lo[2]) - ON_TOP_TOLERANCE,
        direction_deg=math.degrees(math.remainder(distribution.mu_phi, 2 * math.pi)),
        angular_spread_deg=angular_spread_degrees(distribution.kappa),
        mu_phi=distribution.mu_phi,
        kappa=distribution.kappa,
        frame_mode=spec.frame_mode,
        scaled_radius=scaled_radius(r_mean, spec, config),
    )


def angular_spread_degrees(kappa: float) -> float:
    """Circular standard deviation sqrt(-2 ln A(kappa)) of a von Mises, in degrees (Mardia & Jupp 2000).

    A(kappa) = I1(kappa) / I0(kappa) is the mean resultant length: about 1/sqrt(kappa) radians
    when concentrated, 180 degrees for no preferred direction.
    """
    from scipy import special  # imported when first needed: scipy.special costs ~0.5 s at start-up

    k = float(kappa)
    if math.isinf(k) and k > 0:
        return 0.0
    if not k > 0.0:  # 0 or NaN: no preferred direction
        return 180.0
    rbar = float(special.i1e(k) / special.i0e(k))
    if rbar <= 0.0:
        return 180.0
    return min(math.degrees(math.sqrt(max(-2.0 * math.log(rbar), 0.0))), 180.0)
