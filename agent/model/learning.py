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

from dataclasses import dataclass, field, replace
from typing import Sequence, cast

import numpy as np

from agent.model.cylindrical import KAPPA_MAX, CylindricalDistribution
from agent.model.frame import CylindricalFrame, FrameConfig, frame_case, frame_for, wrap_angle
from agent.model.predictive import Predictive, PriorConfig, region_bound
from agent.model.robust import Consensus, RobustConfig, consensus, weighted_predictive
from agent.core.defaults import DEFAULT_LEARNER, PAPER_CANDIDATES, PAPER_LEARNER
from agent.core.planning import REDRAWS as REDRAWS, PlanningConfig  # REDRAWS re-exported with its config
from agent.core.relations import FrameMode, RelationSpec, radius_side
from agent.core.seeds import stable_key
from agent.core.world import Demonstration, Task


_FRAMES: dict[tuple[int, int, FrameConfig], tuple[Task, RelationSpec, CylindricalFrame]] = {}
"""Frames by task object: the evaluation plans each task again with every new model, and a
size-aware frame (footprints, their Minkowski sum) costs about half a millisecond to build.
An entry holds its task and spec, so their ids cannot be reused while it is there."""


@dataclass(frozen=True)
class ModelConfig:
    """Hyper-parameters of learning; the defaults are the paper's (n = 2, sigma = 1e-3).

    `LEARNERS` names the presets: "paper" (these defaults) and "default" (size-aware frame,
    prior at prediction time, widen-and-retry planner with a typicality gate).
    """

    frame: FrameConfig = field(default_factory=FrameConfig)
    augment_copies: int = 2
    """Noisy copies of a relation's first sample (0 disables augmentation)."""
    augment_sigma: float = 1e-3
    """Standard deviation of the copies' noise, in (r, phi, h) units (scaled radius, radians, scaled height)."""
    kappa_max: float = KAPPA_MAX
    """Cap on the von Mises concentration (a single direction would give kappa = inf)."""
    prior: PriorConfig | None = None
    """A pseudo-observation applied at prediction time (agent.model.predictive); None: the paper's MLE."""
    planning: PlanningConfig | None = None
    """The planner's search (agent.model.placement); None: the paper's one round of candidates."""
    robust: RobustConfig | None = None
    """Which samples the predictive believes (agent.model.robust; needs a prior and the samples);
    None: every sample, as stored."""
    one_sided: tuple[str, ...] = ()
    """Relations whose radius counts one-sided, in the direction their record declares
    (templates/relations.toml `radius`, agent.core.relations.radius_side): "far from" is at least
    the demonstrated distance. Needs a prior (the predictive); () or none: both sides, as the paper."""
    one_sided_shift: float = 0.0
    """The ranking density's mean moved this many radius standard deviations to the safe side
    (of the `one_sided` relations); the region `accepts` is not moved."""
    one_sided_closed: float = 1.0
    """The region of a `one_sided` relation on its closed side: radius offsets count this many
    times (1.5: the region ends 1/1.5 as far below the mean as it did)."""

    def __post_init__(self) -> None:
        if self.augment_copies < 0:
            raise ValueError(f"augment_copies must be >= 0, got {self.augment_copies}")
        if not self.augment_sigma >= 0:
            raise ValueError(f"augment_sigma must be >= 0, got {self.augment_sigma}")
        if not self.one_sided_closed >= 1.0:
            raise ValueError(f"one_sided_closed must be >= 1, got {self.one_sided_closed}")


FAR_FROM_SHARES = (("far_from", 0.5),)
"""The default learner measures "far from" as the centre distance less half the contact distance:
a person means it from the centre and from the edge at once (the judge asks for both), so a
marble keeps half the centre distance a gap would lose and a tray half the gap a centre distance
would (docs/model.md, "Sizes far from the demonstrated ones": 1/4 scored higher on seed 100 but
gives large objects up; 1/2 held out as well or better)."""

ONE_SIDED = ("far_from", "closer", "farther", "close_to")
ONE_SIDED_SHIFT = 3.0
ONE_SIDED_CLOSED = 1.5
"""The default learner reads these relations' radii one-sided, ranks 3 standard deviations to
the safe side and ends the region 1/1.5 as far on the other: a teacher shows "far from" near the
limit, and half a Gaussian's region lies on its wrong side (docs/model.md, "One-sided radii";
chosen on the seed-100 teachers: shift 3 = 4 there; closed 2 and 3 scored higher but cost the
careful teachers their "all after 10")."""

LEARNERS: dict[str, ModelConfig] = {
    PAPER_LEARNER: ModelConfig(),
    DEFAULT_LEARNER: ModelConfig(frame=FrameConfig(kind="size_aware", contact_shares=FAR_FROM_SHARES),
                                 augment_copies=0, prior=PriorConfig(), planning=PlanningConfig(), robust=RobustConfig(),
                                 one_sided=ONE_SIDED, one_sided_shift=ONE_SIDED_SHIFT,
                                 one_sided_closed=ONE_SIDED_CLOSED),
}
"""The learners a user can choose (`--learner`, agent.core.defaults.LEARNER_NAMES); DEFAULT_LEARNER
is the command line's default, PAPER_LEARNER the library's."""


UNGATED_LEVEL: float = PlanningConfig().gate or 0.995
"""The region a model accepts when its planner has no gate (the paper learner): the default
gate's level, so both learners answer "is it ...?" by the same kind of region. The paper
learner places the densest feasible candidate whether or not it lies inside (as the paper does)."""

WALK_STEPS = 12
"""At most this many steps of the walk `LearnedModel.accepts` takes down the region's distance for a tolerance."""
GRADIENT_STEP = 1e-4
"""Metres; the central differences of that walk's gradient."""


def learner_config(name: str) -> ModelConfig:
    """The ModelConfig of a named learner; ValueError naming the choices otherwise."""
    try:
        return LEARNERS[name]
    except KeyError:
        raise ValueError(f"unknown learner {name!r}; choose one of {', '.join(LEARNERS)}") from None


def default_candidates(config: ModelConfig) -> int:
    return config.planning.candidates if config.planning is not None else PAPER_CANDIDATES


def scaled_radius(r_mean: float, spec: RelationSpec, config: ModelConfig) -> float | None:
    """A model's mean radius where it is in units of the references' size (can the target be
    "in the middle" of them?); None for a size-aware gap radius, metres beyond contact."""
    if config.frame.kind == "size_aware" and frame_case(spec, config.frame) == "gap":
        return None
    return r_mean


def demonstration_coords(demo: Demonstration, spec: RelationSpec, config: ModelConfig = ModelConfig()) -> np.ndarray:
    """(3,) (r, phi, h) of the target's final position, in the frame of the demonstration's initial scene."""
    frame = frame_for(demo.task, spec, config.frame)
    return cast(np.ndarray, frame.to_cylindrical(demo.target_final_position[None, :])[0])


def augmented_copies(x: np.ndarray, demo_id: str, config: ModelConfig = ModelConfig()) -> np.ndarray:
    """(augment_copies, 3) noisy copies of the first sample x, reproducible from the demonstration id."""
    rng = np.random.default_rng(stable_key(demo_id))
    copies = np.asarray(x, float) + rng.normal(0.0, config.augment_sigma, (config.augment_copies, 3))
    copies[:, 1] = wrap_angle(copies[:, 1])
    return cast(np.ndarray, copies)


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

    def __init__(self, distribution: CylindricalDistribution, spec: RelationSpec, config: ModelConfig = ModelConfig(),
                 samples: np.ndarray | None = None) -> None:
        """`samples`: the (N, 3) samples the distribution was fitted to, in order (the memory's), for
        `config.robust`; without them every sample counts, as stored."""
        if distribution.n == 0:
            raise ValueError("a LearnedModel needs a distribution fitted to at least one sample")
        self.distribution = distribution
        self.spec = spec
        self.config = config
        self.planning = config.planning
        self.samples = None if samples is None else np.asarray(samples, float).reshape(-1, 3)
        self._predictive: dict[str, Predictive] = {}
        self._consensus: dict[str, Consensus] = {}

    def frame(self, task: Task) -> CylindricalFrame:
        """The task's frame, built once per task object (for every model of this relation)."""
        key = (id(task), id(self.spec), self.config.frame)
        hit = _FRAMES.get(key)
        if hit is not None:
            return hit[2]
        if len(_FRAMES) >= 256:
            _FRAMES.clear()
        frame = frame_for(task, self.spec, self.config.frame)
        _FRAMES[key] = (task, self.spec, frame)
        return frame

    def predictive(self, task: Task) -> Predictive | None:
        """The prior-widened predictive for this task's frame case; None for the paper's MLE.

        The paper's frame has box units for every relation, so it takes the "stacked" spread.
        """
        if self.config.prior is None:
            return None
        case = self.case(task)
        if case not in self._predictive:
            self._predictive[case] = self.one_sided(self.fitted(case))
        return self._predictive[case]

    def case(self, task: Task) -> str:
        """The frame case of this relation for a task's references (agent.model.frame.frame_case);
        the paper's frame has box units for every relation, so it is always "stacked"."""
        if self.config.frame.kind == "paper":
            return "stacked"
        return frame_case(self.spec, self.config.frame, len(task.references))

    def fitted(self, case: str) -> Predictive:
        """The predictive of the believed samples for a frame case, before the one-sided reading."""
        assert self.config.prior is not None
        agreement = self.consensus(case)
        if agreement is None or agreement.unanimous:
            return Predictive.of(self.distribution, self.config.prior, case)
        assert self.samples is not None
        return weighted_predictive(self.samples, agreement.weights, self.config.prior, case, self.config.kappa_max)

    def one_sided(self, predictive: Predictive) -> Predictive:
        """`predictive` read one-sided if the relation is one of `config.one_sided` (ONE_SIDED)."""
        side = radius_side(self.spec.id) if self.spec.id in self.config.one_sided else 0
        if not side:
            return predictive
        return replace(predictive, open_side=side, shift=self.config.one_sided_shift,
                       closed_scale=self.config.one_sided_closed)

    def consensus(self, case: str) -> Consensus | None:
        """Which samples this frame case's predictive believes (agent.model.robust), worked out once
        per model; None without `config.robust`, a prior or the samples: all of them."""
        robust, prior = self.config.robust, self.config.prior
        if robust is None or prior is None or self.samples is None or len(self.samples) < 2:
            return None
        if case not in self._consensus:
            self._consensus[case] = consensus(self.samples, prior, case, self.config.kappa_max, robust,
                                              self.directional(case))
        return self._consensus[case]

    def directional(self, case: str) -> bool:
        """Does a careful person fix the azimuth (so two samples can contradict in it alone)? Not
        for close to and far from (measured from where the target started) nor on top of."""
        return case != "stacked" and self.spec.frame_mode is not FrameMode.TOWARD_TARGET

    def agrees(self, task: Task) -> bool:
        """Do the demonstrations this model believes agree for this task's frame case? False: two (or
        more) contradict each other and none can be outvoted, so the robot should ask, not place."""
        if self.config.prior is None:
            return True
        agreement = self.consensus(self.case(task))
        return agreement is None or agreement.agreed

    def propose(self, task: Task, n: int, rng: np.random.Generator, spread: float = 1.0) -> np.ndarray:
        """(n, 3) world positions sampled from the distribution; negative radii are clipped to 0.

        `spread` scales the predictive's standard deviations (the planner's widen-and-retry).
        """
        frame = self.frame(task)
        predictive = self.predictive(task)
        if predictive is None:
            coords = self.distribution.sample(n, rng)
        else:
            coords = predictive.sample(n, rng, spread)
        if frame.contact is None:  # a gap radius may be negative (overlap); a plain radius may not
            coords[:, 0] = np.maximum(coords[:, 0], 0.0)
        return frame.to_world(coords)

    def propose_scored(self, task: Task, n: int, rng: np.random.Generator, spread: float = 1.0,
                       within: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """`propose`, with each proposal's log density (the planner's order), computed from the
        drawn coordinates rather than mapped back from the world (the same numbers, bar
        rounding and clipped radii, at a fraction of the cost). `within` a level (e.g. the
        gate's 0.995): drawn evenly over that region of the predictive instead (the redraws)."""
        frame = self.frame(task)
        predictive = self.predictive(task)
        if predictive is None:
            coords = self.distribution.sample(n, rng)
        elif within is not None:
            coords = predictive.sample_within(n, rng, within)
        else:
            coords = predictive.sample(n, rng, spread)
        if frame.contact is None:
            coords[:, 0] = np.maximum(coords[:, 0], 0.0)
        scores = self.distribution.logpdf(coords) if predictive is None else predictive.logpdf(coords)
        return frame.to_world(coords), scores

    def assess(self, task: Task, positions: np.ndarray, level: float | None) -> tuple[np.ndarray, np.ndarray]:
        """(log density, inside the `level` region) of world positions, from one change of frame;
        level None: every position counts as typical."""
        coords = self.frame(task).to_cylindrical(positions)
        predictive = self.predictive(task)
        if predictive is None:
            return self.distribution.logpdf(coords), np.ones(len(coords), bool)
        return predictive.logpdf_and_typical(coords, level)

    def log_density(self, task: Task, positions: np.ndarray) -> np.ndarray:
        """(N,) log p(r, phi, h) of world positions (e.g. resting positions from the simulator)."""
        coords = self.frame(task).to_cylindrical(positions)
        predictive = self.predictive(task)
        return self.distribution.logpdf(coords) if predictive is None else predictive.logpdf(coords)

    @property
    def level(self) -> float:
        """The region `accepts` tests: the planner's gate, or UNGATED_LEVEL without one."""
        gate = self.planning.gate if self.planning is not None else None
        return UNGATED_LEVEL if gate is None else gate

    def accepts(self, task: Task, positions: np.ndarray, tolerance: float = 0.0) -> np.ndarray:
        """(N,) bool: the one test of "is this an instance of the relation" (docs/model.md "One criterion").

        Inside the `level` region of the predictive (the default learner; at tolerance 0 exactly
        the gate its planner places by, `assess`) or of the paper's MLE distribution: the
        squared distance z² of (r, h) + 2κ(1 − cos Δφ) ≤ χ²₃(level). With `tolerance` (metres),
        a position outside is accepted too when a walk of that length down the squared distance
        (`_walk_in`) enters the region, so an object that settled a few millimetres from where
        the planner accepted it is still judged where it was meant to be.
        """
        pts = np.asarray(positions, float).reshape(-1, 3)
        if not self.agrees(task):  # contradicting demonstrations: the planner asks, so nothing holds either
            return np.zeros(len(pts), bool)
        bound = region_bound(self.level)
        inside = np.asarray(self.squared_distance(task, pts) <= bound, bool)
        if tolerance > 0 and not inside.all():
            out = np.flatnonzero(~inside)
            inside[out] = self._walk_in(task, pts[out], bound, tolerance)
        return inside

    def squared_distance(self, task: Task, positions: np.ndarray) -> np.ndarray:
        """(N,) the squared distance `accepts` bounds: ~χ²(3) under the predictive (the paper's MLE without a prior)."""
        coords = self.frame(task).to_cylindrical(positions)
        predictive = self.predictive(task)
        return self.distribution.squared_distance(coords) if predictive is None else predictive.squared_distance(coords)

    def _walk_in(self, task: Task, positions: np.ndarray, bound: float, tolerance: float) -> np.ndarray:
        """(N,) bool: does a walk of at most `tolerance` metres down the squared distance enter the region?

        Each step goes along the steepest descent (central differences) as far as the linear
        estimate says the region's boundary is (aimed 1 % inside), never beyond what is left of
        `tolerance`: where the distance is steep (a thin reference scales the height to
        millimetres) the steps shrink instead of stepping over the region. The walk ends within
        `tolerance` of where it started, so nothing farther than that is ever accepted."""
        x = positions.copy()
        left = np.full(len(x), float(tolerance))
        reached = np.zeros(len(x), bool)
        for _ in range(WALK_STEPS):
            d2 = self.squared_distance(task, x)
            reached |= d2 <= bound
            active = ~reached & (left > 1e-9)
            if not active.any():
                break
            grad = np.stack([self.squared_distance(task, x + e) - self.squared_distance(task, x - e)
                             for e in np.eye(3) * GRADIENT_STEP], axis=1) / (2.0 * GRADIENT_STEP)
            norm = np.linalg.norm(grad, axis=1)
            step = np.where(active & (norm > 0), np.minimum(left, (d2 - 0.99 * bound) / np.maximum(norm, 1e-300)), 0.0)
            x = x - (step / np.maximum(norm, 1e-300))[:, None] * grad
            left -= step
        return reached | (self.squared_distance(task, x) <= bound)

    def typical(self, task: Task, positions: np.ndarray, level: float) -> np.ndarray:
        """(N,) bool: world positions inside the `level` region of the un-widened predictive."""
        predictive = self.predictive(task)
        if predictive is None:
            return np.ones(len(np.atleast_2d(positions)), bool)
        return predictive.typical(self.frame(task).to_cylindrical(positions), level)

    def __repr__(self) -> str:
        return f"LearnedModel({self.spec.id}, {self.distribution!r})"
