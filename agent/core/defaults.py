"""The defaults more than one part shares, each named once.

Light on purpose (no numpy): the command line builds its parser from these without loading the
model. The presets themselves are agent.model.learning.LEARNERS, keyed by these names.

Two learners are "the default" in two places, on purpose: the library (ModelConfig(),
SessionOptions, EvaluationConfig, DialogueConfig) defaults to the paper's method with the
paper's candidates, so that a configuration built without choices reproduces Kartmann & Asfour
2023 and the pinned transcripts and reports; the command line defaults to DEFAULT_LEARNER, the
one a user should get, with that learner's own number of candidates.
"""

from __future__ import annotations

PAPER_LEARNER = "paper"
"""The method as published: the library's default (see above)."""
DEFAULT_LEARNER = "default"
"""Size-aware frame, prior, widen-and-retry planner with a typicality gate: the command line's default."""
LEARNER_NAMES = (DEFAULT_LEARNER, PAPER_LEARNER)
"""The learners a user can choose (`--learner`), in the order the help lists them."""

PAPER_PROTOCOL = "paper"
"""The paper's teacher (§5.1): a demonstration only when the robot finds no feasible placement."""
CORRECTIONS_PROTOCOL = "corrections"
"""A teacher who also judges every placement and, when it is wrong, shows the right place."""
PROTOCOLS = (PAPER_PROTOCOL, CORRECTIONS_PROTOCOL)
"""The evaluation's teachers (`evaluate --protocol`, docs/evaluation.md)."""

PAPER_CANDIDATES = 50
"""The paper's candidates per plan (§4.4), for learners without a PlanningConfig."""
MAX_CANDIDATES = 1000
"""At most this many placing candidates per plan (`--candidates`): each may cost a feasibility check,
so planning time, and the wait for the robot's first reply, grows with them (docs/reliability.md)."""
