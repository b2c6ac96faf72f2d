"""Transfer between relations (issue 27; the paper's future work): a model borrowed from a related one.

A relation the robot has not been shown may start from the demonstrations of one it knows
(templates/transfer.toml says which, agent.core.relations.transfer_sources in what order): each
of the source's demonstrations becomes one sample of the relation, changed by the link's rule,
and the model is fitted to those samples as if they were its own. It is a prior: alone while the
relation has no sample of its own (LongTermMemory.model); after that, with the default learner,
blended into the relation's own model as pseudo-observations worth one observation, whose share
fades as the own samples arrive (BlendedModel; the paper learner drops it at the first). The
relation's own statistics, batch or incremental, never see it.

The rules, one per kind of link:
  mirrored    the source's sample turned half a turn: azimuth + pi
  rotated     a quarter turn: azimuth + pi/2 (counter-clockwise), - pi/2 read backwards
  complement  the final position moved along the line from the reference so that its distance d
              becomes 2 d0 - d (d0: where the target started), then measured in the relation's
              frame: as far beyond the start as it was inside it ("closer" by a factor f becomes
              "farther" by 2 - f, "close to" becomes "far from"); the reciprocal d0**2 / d was
              measured too and lost (docs/model.md, "Transfer between relations")
  widened     the same final position, measured as the relation measures it (between -> among)
  like        the same, for a pair taught in conversation ("'next to' is like 'close to'")
"""

from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np

from agent.core.relations import LIKE, RelationSpec, TransferLink
from agent.core.world import Demonstration
from agent.model.cylindrical import CylindricalDistribution
from agent.model.frame import frame_for, wrap_angle
from agent.model.learning import LearnedModel, ModelConfig, demonstration_coords, stream_of
from agent.model.predictive import Predictive
from agent.model.robust import RobustConfig, contradicts, weighted_predictive

Rule = Callable[[Demonstration, RelationSpec, RelationSpec, bool, ModelConfig], np.ndarray]
"""(source demonstration, source spec, relation spec, inverse, config) -> the relation's (3,) sample."""


def _turned(by: float) -> Rule:
    def turn(demo: Demonstration, source: RelationSpec, spec: RelationSpec, inverse: bool,
             config: ModelConfig) -> np.ndarray:
        x = demonstration_coords(demo, source, config).copy()
        x[1] = float(wrap_angle(x[1] + (-by if inverse else by)))
        return x
    return turn


def measured_as(demo: Demonstration, spec: RelationSpec, config: ModelConfig, final: np.ndarray | None = None) -> np.ndarray:
    """(3,) the demonstration's final position (or `final`) in `spec`'s frame of its initial scene."""
    position = demo.target_final_position if final is None else final
    frame = frame_for(demo.task, spec, config.frame)
    return np.asarray(frame.to_cylindrical(np.asarray(position, float)[None, :])[0], float)


def complement_position(demo: Demonstration) -> np.ndarray:
    """The final position moved along the horizontal line from the references' centre so that its
    distance d becomes 2 d0 - d (never below 0), d0 the target's initial distance (height kept)."""
    centre = np.mean([demo.scene.position(r) for r in demo.references], axis=0)
    start = demo.scene.position(demo.target)
    final = np.asarray(demo.target_final_position, float).copy()
    d0 = float(np.hypot(*(start - centre)[:2]))
    offset = (final - centre)[:2]
    d = float(np.hypot(*offset))
    if d < 1e-6 or d0 < 1e-6:
        return final  # on the centre (or started there): no direction to move along
    final[:2] = centre[:2] + offset * (max(2 * d0 - d, 0.0) / d)
    return final


def _complement(demo: Demonstration, source: RelationSpec, spec: RelationSpec, inverse: bool,
                config: ModelConfig) -> np.ndarray:
    return measured_as(demo, spec, config, complement_position(demo))


def _same(demo: Demonstration, source: RelationSpec, spec: RelationSpec, inverse: bool, config: ModelConfig) -> np.ndarray:
    return measured_as(demo, spec, config)


RULES: dict[str, Rule] = {
    "mirrored": _turned(math.pi),
    "rotated": _turned(math.pi / 2),
    "complement": _complement,
    "widened": _same,
    LIKE: _same,
}
"""The kinds of templates/transfer.toml (and "like") and what each does to a source's demonstration."""


def transferred_samples(link: TransferLink, demos: Sequence[Demonstration], source: RelationSpec, spec: RelationSpec,
                        config: ModelConfig) -> np.ndarray:
    """(N, 3) the relation's samples borrowed from the source's demonstrations, in their order."""
    rule = RULES[link.kind]
    return np.array([rule(d, source, spec, link.inverse, config) for d in demos], float).reshape(-1, 3)


class TransferredModel(LearnedModel):
    """A LearnedModel of a relation fitted to samples borrowed from `link.source` (never stored)."""

    def __init__(self, distribution: CylindricalDistribution, spec: RelationSpec, config: ModelConfig,
                 samples: np.ndarray, link: TransferLink) -> None:
        super().__init__(distribution, spec, config, samples if config.robust is not None else None)
        self.transfer = link
        self.borrowed = np.asarray(samples, float).reshape(-1, 3)
        """The borrowed samples, whatever `config.robust` (a BlendedModel's prior)."""

    def __repr__(self) -> str:
        return f"TransferredModel({self.spec.id} from {self.transfer.source}, {self.distribution!r})"


def transferred_model(link: TransferLink, demos: Sequence[Demonstration], source: RelationSpec, spec: RelationSpec,
                      config: ModelConfig) -> TransferredModel | None:
    """The relation's model from the source's demonstrations by the link's rule; None without any."""
    if not demos:
        return None
    samples = transferred_samples(link, demos, source, spec, config)
    stream = stream_of(samples, demos[0].id, config)
    return TransferredModel(CylindricalDistribution.fit(stream, config.kappa_max), spec, config, samples, link)


def transfer_of(model: object) -> TransferLink | None:
    """The link a model was borrowed by; None for a relation's own model (or none)."""
    link = getattr(model, "transfer", None)
    return link if isinstance(link, TransferLink) else None


class BlendedModel(LearnedModel):
    """A relation's own model with the model borrowed from a related one kept as its prior.

    The borrowed samples enter the predictive (agent.model.predictive) as pseudo-observations
    worth `PriorConfig.weight` observations in all (the weight the learner's own generic prior
    has: one), each sample an equal share; the relation's n own samples weigh 1 each, so the
    borrowed model's share fades as 1 / (n + 1). Unless one of the own samples the model believes
    contradicts it (agent.model.robust.contradicts, the conflict limits two demonstrations are
    tested by): a prior the relation's own demonstrations contradict is dropped. Built at
    prediction time only: the stored statistics and samples are the relation's own.
    """

    def __init__(self, distribution: CylindricalDistribution, spec: RelationSpec, config: ModelConfig,
                 samples: np.ndarray, borrowed: np.ndarray, link: TransferLink) -> None:
        if config.prior is None:
            raise ValueError("a borrowed prior needs a learner with a prior (the default learner)")
        super().__init__(distribution, spec, config, samples)
        self.borrowed = np.asarray(borrowed, float).reshape(-1, 3)
        self.prior_link = link
        """The link the prior was borrowed by (not `transfer`: the relation has been shown, its plans are its own)."""

    def fitted(self, case: str) -> Predictive:
        blend = self.blend(case)
        if blend is None:
            return super().fitted(case)
        assert self.config.prior is not None
        return weighted_predictive(*blend, self.config.prior, case, self.config.kappa_max)

    def blend(self, case: str) -> tuple[np.ndarray, np.ndarray] | None:
        """(samples, weights) the predictive of this frame case is fitted to: the own samples as
        believed, then the borrowed ones sharing the prior's weight; None where an own sample
        contradicts the borrowed model, which is then dropped (the own samples alone)."""
        prior = self.config.prior
        assert prior is not None and self.samples is not None
        agreement = self.consensus(case)
        believed = np.ones(len(self.samples)) if agreement is None else agreement.weights
        borrowed = weighted_predictive(self.borrowed, np.ones(len(self.borrowed)), prior, case, self.config.kappa_max)
        if contradicts(borrowed, self.samples[believed > 0], self.config.robust or RobustConfig(),
                       self.directional(case)).any():
            return None
        share = np.full(len(self.borrowed), prior.weight / len(self.borrowed))
        return np.vstack([self.samples, self.borrowed]), np.concatenate([believed, share])

    def __repr__(self) -> str:
        return f"BlendedModel({self.spec.id}, prior from {self.prior_link.source}, {self.distribution!r})"


def blended_model(own: LearnedModel, borrowed: LearnedModel | None) -> LearnedModel:
    """`own` with `borrowed` (a TransferredModel of the same relation) as its prior, if the learner
    has a prior to blend into and `borrowed` its samples; otherwise `own` as it is (the paper learner)."""
    if not isinstance(borrowed, TransferredModel) or own.samples is None or own.config.prior is None:
        return own
    return BlendedModel(own.distribution, own.spec, own.config, own.samples, borrowed.borrowed, borrowed.transfer)
