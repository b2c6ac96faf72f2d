"""What the recorder is shown: plans and models as the Recorder port's views (agent.core.ports).

The domain work (the references' box, points drawn from the model, the model in centimetres)
is done here, on the domain's side, so that the recorder (an adapter) only logs what it is
given and the recording says what the robot says (agent.dialogue.meta).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from agent.core.ports import ModelView, PlacementModel, PlanLike, PlanView, Reason
from agent.core.world import Task, references_aabb
from agent.model.transfer import transfer_of
from agent.dialogue.meta import learned_in_units, model_rows, where_taught
from agent.dialogue.replies import render

if TYPE_CHECKING:
    from agent.memory.ports import Memory

DISTRIBUTION_POINTS = 300
"""Points drawn from the model around the references for each plan (an illustration)."""


def plan_view(task: Task, plan: PlanLike, model: PlacementModel | None, points: int = DISTRIBUTION_POINTS,
              hypothetical: bool = False) -> PlanView:
    """The plan with its task's names, the references' box, `points` drawn from the model and
    which feasible candidates the model accepts (PlacementModel.accepts: the verdict the robot
    places by and answers "is it ...?" by).

    The drawing has its own generator, seeded alike every time, so it never touches the
    dialogue's randomness and is the same in every run.
    """
    lo, hi = references_aabb(task.scene, task.references)
    drawn, densities = np.zeros((0, 3)), np.zeros(0)
    if model is not None and points > 0:
        drawn = np.asarray(model.propose(task, points, np.random.default_rng(0)), float).reshape(-1, 3)
        densities = np.asarray(model.log_density(task, drawn), float).reshape(-1)
    link = transfer_of(plan)
    candidates = np.asarray(plan.candidates, float).reshape(-1, 3)
    feasible = np.array([r is Reason.OK for r in plan.reasons], bool).reshape(-1)
    accepted = np.zeros(len(candidates), bool)
    if model is not None and feasible.any() and len(feasible) == len(candidates):
        accepted[feasible] = model.accepts(task, candidates[feasible])
    return PlanView(
        target=task.target, relation=task.relation, references=tuple(task.references), status=plan.status,
        candidates=candidates, scores=np.asarray(plan.scores, float).reshape(-1), reasons=tuple(plan.reasons),
        chosen=None if plan.position is None else np.asarray(plan.position, float).reshape(3),
        references_box=(lo, hi), distribution=drawn, densities=densities, accepted=accepted,
        borrowed=None if link is None else f"{link.source}, {link.kind}", hypothetical=hypothetical,
    )


def model_view(memory: Memory, relation: str) -> ModelView:
    """The relation's model as the reply and `memory show` word it; only the count if nothing is learned."""
    entry = memory.entry(relation)
    n = entry.n_demonstrations if entry is not None else 0
    count = (render("model_demonstrations"), str(n))
    m = learned_in_units(memory, relation)
    if m is None:
        return ModelView(relation, n, (count,))
    return ModelView(relation, n, (count, *model_rows(m)), where=where_taught(m), distance_cm=m.distance_cm,
                     height_cm=m.bottom_cm, direction_deg=m.direction_deg, angular_spread_deg=m.angular_spread_deg)
