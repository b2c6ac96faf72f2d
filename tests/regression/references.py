"""The small evaluation the regression test pins, and the command that re-pins it on purpose.

    .venv/bin/python -m tests.regression.references            # every learner preset
    .venv/bin/python -m tests.regression.references default    # one preset

writes tests/data/evaluation-<learner>.json. Run it only when a change to the person, the judge,
the planner or a learner is *meant* to change the results, and commit the new references in the
same commit as that change.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from app.commands.evaluate import DEFAULT_DEMOS, make_sim_parts
from agent.core.formats import read_demonstrations
from agent.evaluation.scenarios import EvaluationConfig, evaluate, results_part
from agent.model.learning import LEARNERS, default_candidates, learner_config

DATA = Path(__file__).resolve().parents[1] / "data"
SMALL = dict(relations=("close_to", "between"), repetitions=2, seed=0)
"""2 relations x 2 repetitions: close_to (a judge threshold) and between (two references)."""


def learners() -> tuple[str, ...]:
    """The learner presets to pin: every one a user can choose."""
    return tuple(LEARNERS)


def reference_path(learner: str) -> Path:
    return DATA / f"evaluation-{learner}.json"


def small_config(learner: str) -> EvaluationConfig:
    """The small evaluation with the learner's own number of candidates, as a user would run it."""
    return EvaluationConfig(**SMALL, workers=1, learner=learner,  # type: ignore[arg-type]  # SMALL holds the right types
                            candidates=default_candidates(learner_config(learner)))


def pinned_part(report: dict[str, Any]) -> dict[str, Any]:
    """What the reference pins: the results, not the timings nor the package version."""
    part = results_part(report)
    part["config"] = {k: v for k, v in part["config"].items() if k != "version"}
    return part


def small_report(learner: str) -> dict[str, Any]:
    return pinned_part(evaluate(read_demonstrations(DEFAULT_DEMOS), small_config(learner), make_sim_parts).to_dict())


def main(argv: list[str]) -> int:
    for learner in argv or learners():
        path = reference_path(learner)
        path.write_text(json.dumps(small_report(learner), indent=1, sort_keys=True) + "\n", encoding="utf-8")
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
