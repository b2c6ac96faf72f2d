"""From demonstrations to a placing model (paper §4.3): samples, augmentation, LearnedModel.

A demonstration becomes one sample: the target's final position (bounding-box centre) in the
cylindrical frame of its initial scene. The first sample of a relation holds no variance, so
the stream is augmented, as in the paper, with `augment_copies` noisy copies of it. The copies
are drawn from a generator seeded by the demonstration's id, so the batch refit (which
regenerates them from the first stored demonstration) and the incremental update (which drew
them when that demonstration arrived) see the very same stream:

    [x1, x1 + eps_1, ..., x1 + eps_n, x2, x3, ...]
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from agent.model.cylindrical import KAPPA_MAX, CylindricalDistribution
from agent.model.frame import FrameConfig, frame_for, wrap_angle
from agent.core.relations import RelationSpec
from agent.core.seeds import stable_key
from agent.core.world import Demonstration, Task


@dataclass(frozen=True)
class ModelConfig:
    """Hyper-parameters of learning; the defaults are the paper's (n = 2, sigma = 1e-3)."""

    frame: FrameConfig = field(default_factory=FrameConfig)
    augment_copies: int = 2
    """Noisy copies of a relation's first sample (0 disables augmentation)."""
    augment_sigma: float = 1e-3
    """Standard deviation of the copies' noise, in (r, phi, h) units (scaled radius, radians, scaled height)."""
    kappa_max: float = KAPPA_MAX
    """Cap on the von Mises concentration (a single direction would give kappa = inf)."""

    def __post_init__(self) -> None:
        if self.augment_copies < 0:
            raise ValueError(f"augment_copies must be >= 0, got {self.augment_copies}")
        if not self.augment_sigma >= 0:
            raise ValueError(f"augment_sigma must be >= 0, got {self.augment_sigma}")


def demonstration_coords(demo: Demonstration, spec: RelationSpec, config: ModelConfig = ModelConfig()) -> np.ndarray:
    """(3,) (r, phi, h) of the target's final position, in the frame of the demonstration's initial scene."""
    frame = frame_for(demo.task, spec, config.frame)
    return frame.to_cylindrical(demo.target_final_position[None, :])[0]


def augmented_copies(x: np.ndarray, demo_id: str, config: ModelConfig = ModelConfig()) -> np.ndarray:
    """(augment_copies, 3) noisy copies of the first sample x, reproducible from the demonstration id."""
    rng = np.random.default_rng(stable_key(demo_id))
    copies = np.asarray(x, float) + rng.normal(0.0, config.augment_sigma, (config.augment_copies, 3))
    copies[:, 1] = wrap_angle(copies[:, 1])
    return copies


def sample_stream(demos: Sequence[Demonstration], spec: RelationSpec, config: ModelConfig = ModelConfig()) -> np.ndarray:
    """(M, 3) the stream a relation's model is fitted to: the samples in order, the first one augmented."""
    if not demos:
        return np.zeros((0, 3))
    xs = np.array([demonstration_coords(d, spec, config) for d in demos])
    return stream_of(xs, demos[0].id, config)


def stream_of(samples: np.ndarray, first_id: str, config: ModelConfig = ModelConfig()) -> np.ndarray:
    """(M, 3) the stream of (N, 3) samples whose first came from demonstration `first_id`."""
    xs = np.asarray(samples, float).reshape(-1, 3)
    if len(xs) == 0:
        return xs
    return np.vstack([xs[:1], augmented_copies(xs[0], first_id, config), xs[1:]])


def fit_demonstrations(demos: Sequence[Demonstration], spec: RelationSpec, config: ModelConfig = ModelConfig()) -> CylindricalDistribution:
    """Batch update (paper eq. update-model-impl): MLE over all demonstrations' stream."""
    return CylindricalDistribution.fit(sample_stream(demos, spec, config), config.kappa_max)


def update_with_demonstration(
    distribution: CylindricalDistribution | None, demo: Demonstration, spec: RelationSpec, config: ModelConfig = ModelConfig()
) -> CylindricalDistribution:
    """Incremental update (paper eq. update-model-fully-incremental): old model + one demonstration."""
    return add_sample(distribution, demonstration_coords(demo, spec, config), demo.id, config)


def add_sample(distribution: CylindricalDistribution | None, x: np.ndarray, demo_id: str,
               config: ModelConfig = ModelConfig()) -> CylindricalDistribution:
    """The model after one more sample x of demonstration `demo_id`; the first sample brings its copies."""
    if distribution is not None and distribution.n > 0:
        return distribution.update(x)
    d = CylindricalDistribution.empty(config.kappa_max).update(x)
    for c in augmented_copies(x, demo_id, config):
        d = d.update(c)
    return d


class LearnedModel:
    """A PlacementModel from a learned cylindrical distribution, evaluated in each task's own frame."""

    def __init__(self, distribution: CylindricalDistribution, spec: RelationSpec, config: ModelConfig = ModelConfig()) -> None:
        if distribution.n == 0:
            raise ValueError("a LearnedModel needs a distribution fitted to at least one sample")
        self.distribution = distribution
        self.spec = spec
        self.config = config

    def propose(self, task: Task, n: int, rng: np.random.Generator) -> np.ndarray:
        """(n, 3) world positions sampled from the distribution; negative radii are clipped to 0."""
        coords = self.distribution.sample(n, rng)
        coords[:, 0] = np.maximum(coords[:, 0], 0.0)
        return frame_for(task, self.spec, self.config.frame).to_world(coords)

    def log_density(self, task: Task, positions: np.ndarray) -> np.ndarray:
        """(N,) log p(r, phi, h) of world positions (e.g. resting positions from the simulator)."""
        return self.distribution.logpdf(frame_for(task, self.spec, self.config.frame).to_cylindrical(positions))

    def __repr__(self) -> str:
        return f"LearnedModel({self.spec.id}, {self.distribution!r})"
