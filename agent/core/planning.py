"""How the planner searches for a model that asks for it (agent.model.placement).

A PlacementModel whose `planning` is None is planned as in the paper: one round of candidates,
checked, the densest feasible one taken. One with a PlanningConfig is searched: density order,
early stop, widen-and-retry, typicality gate. The configuration is a value of the planner's port
(agent.core.ports.PlacementModel.planning), so it lives here, below the model that carries it.
"""

from __future__ import annotations

from dataclasses import dataclass

REDRAWS = ("typical", "widen")


@dataclass(frozen=True)
class PlanningConfig:
    """How a learner's planner searches (agent.model.placement); None in ModelConfig: the paper's."""

    candidates: int = 1000
    """Candidates drawn per round (the CLI's default --candidates for this learner). Drawing and
    scoring are cheap; only the checked ones cost, and most plans check only the first chunk."""
    retries: int = 3
    """Rounds redrawn while no candidate is acceptable."""
    redraw: str = "widen"
    """How a round is redrawn: "widen", from the predictive with the spread x growth**k;
    "typical", evenly over the gate's region, where an acceptable candidate must lie (with a
    gate only; docs/model.md says why it is not the default)."""
    growth: float = 1.25
    gate: float | None = 0.995
    """Accept only feasible candidates inside this region of the (un-widened) predictive;
    None: always place the best feasible one."""
    first_chunk: int = 16
    """Candidates checked first, in density order."""
    chunk_growth: int = 1
    """Each later chunk is this many times the one before (e.g. 4: 16, 64, 256, ...); 1: all the
    rest at once (the default: with the checker's near pairs settled in numpy, a call's fixed
    cost no longer outweighs checking the rest together, docs/model.md)."""
    budget: int | None = None
    """At most this many candidates checked per plan, over all rounds (None: no limit)."""
    retry_untypical: bool = True
    """Redraw also when candidates were feasible but none was typical; False: only when none was feasible."""

    def __post_init__(self) -> None:
        if self.candidates < 1 or self.retries < 0 or self.first_chunk < 1 or self.chunk_growth < 1:
            raise ValueError("candidates, first_chunk and chunk_growth must be >= 1, retries >= 0")
        if self.redraw not in REDRAWS:
            raise ValueError(f"redraw must be one of {REDRAWS}, got {self.redraw!r}")
        if not self.growth >= 1.0:
            raise ValueError(f"growth must be >= 1, got {self.growth!r}")
        if self.gate is not None and not 0.0 < self.gate < 1.0:
            raise ValueError(f"gate must be in (0, 1) or None, got {self.gate!r}")
