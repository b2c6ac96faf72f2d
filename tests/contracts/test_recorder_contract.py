"""The Recorder port's contract, run alike on the rerun recorder, the null recorder and the tests' double.

What every recorder must do with the views the domain computed (agent.core.ports): take every
call in the order a session makes it, models before any plan included, plans without
candidates, models with nothing learned; leave the views as they were given; close twice.
Those that keep what they were given keep the domain's words and numbers unchanged.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import pytest

from agent.core.outcomes import GroundedCommand
from agent.core.ports import LinkPose, ModelView, NullRecorder, PlanView, Reason, Recorder
from agent.core.world import Scene, SceneObject
from tests.dialogue.doubles import ListRecorder

SCENE = Scene((
    SceneObject("plate", "cylinder", (0.24, 0.24, 0.02), (0.0, 0.0, 0.01)),
    SceneObject("cup", "cylinder", (0.08, 0.08, 0.10), (-0.3, 0.2, 0.05)),
))
ARM = [LinkPose("base", (0.0, -0.45, 0.0), (0.0, 0.0, 0.0, 1.0))]
BOX = (np.array([-0.12, -0.12, 0.0]), np.array([0.12, 0.12, 0.02]))
ROWS = (("demonstrations", "2"), ("gap between the objects", "4.6 ± 0.6 cm"), ("angular spread", "± 5.5°"))


def a_plan() -> PlanView:
    candidates = np.array([[0.2, 0.0, 0.05], [0.9, 0.0, 0.05], [0.0, 0.0, 0.05]])
    return PlanView("cup", "right_of", ("plate",), "ok", candidates, np.array([-1.0, np.nan, np.nan]),
                    (Reason.OK, Reason.OFF_TABLE, Reason.COLLISION), candidates[0].copy(), BOX,
                    np.array([[0.2, 0.01, 0.05], [0.21, 0.0, 0.05]]), np.array([-1.0, -1.5]))


def no_model_plan() -> PlanView:
    empty = np.zeros((0, 3))
    return PlanView("cup", "right_of", ("plate",), "no_model", empty, np.zeros(0), (), None, BOX, empty, np.zeros(0))


MODEL = ModelView("right_of", 2, ROWS, where="as taught for plate", distance_cm=4.6, height_cm=0.0,
                  direction_deg=-3.0, angular_spread_deg=5.5)
NOTHING_LEARNED = ModelView("right_of", 0, (("demonstrations", "0"),))


Kept = tuple[str | None, tuple[tuple[str, str], ...]]
"""A model as kept: where it was measured, and its (what, value) rows."""


@dataclass
class Subject:
    """A recorder under test, and how to read back the models it kept (None: it keeps nothing)."""

    recorder: Recorder
    kept_models: Callable[[], list[Kept]] | None


def rerun_subject(tmp_path: Path) -> Subject:
    from recorder.recording import RerunRecorder
    from tests.dialogue.rrd import columns

    path = tmp_path / "contract.rrd"
    rec = RerunRecorder(path)

    def kept() -> list[Kept]:
        rec.close()
        return [_read_panel(cell[0]) for cell in columns(path).get("/model/right_of/summary", {}).get("TextDocument:text", [])]

    return Subject(rec, kept)


def _read_panel(markdown: str) -> Kept:
    """A model panel read back: the line under the heading, and the table's rows."""
    lines = [line for line in markdown.splitlines() if line.strip()]
    where = lines[1] if len(lines) > 1 and not lines[1].startswith("|") else None
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in lines if line.startswith("| ") and line != "| | |"]
    return where, tuple((what, value) for what, value in cells)


def list_subject(tmp_path: Path) -> Subject:
    rec = ListRecorder()
    return Subject(rec, lambda: [(m.where, m.rows) for m in rec.models])


def null_subject(tmp_path: Path) -> Subject:
    return Subject(NullRecorder(), None)


SUBJECTS = {"rerun": rerun_subject, "list double": list_subject, "null": null_subject}


@pytest.fixture(params=sorted(SUBJECTS))
def subject(request: pytest.FixtureRequest, tmp_path: Path) -> Subject:
    return SUBJECTS[request.param](tmp_path)


@pytest.fixture(params=[k for k in sorted(SUBJECTS) if k != "null"])
def keeping(request: pytest.FixtureRequest, tmp_path: Path) -> Subject:
    return SUBJECTS[request.param](tmp_path)


def port_methods() -> list[str]:
    return [name for name, member in vars(Recorder).items() if callable(member) and not name.startswith("_")]


def test_it_has_every_method_of_the_port_with_the_ports_parameters(subject: Subject) -> None:
    for name in port_methods():
        mine = inspect.signature(getattr(subject.recorder, name))
        port = inspect.signature(getattr(Recorder, name))
        assert list(mine.parameters) == [p for p in port.parameters if p != "self"], name


def test_it_takes_a_whole_turn_in_the_order_a_session_logs_it(subject: Subject) -> None:
    rec = subject.recorder
    rec.set_step(1)
    rec.log_utterance("person", "put the cup to the right of the plate")
    rec.log_state("idle", "understand", "hear")
    rec.log_outcome(GroundedCommand("cup", "right_of", ("plate",)))
    rec.log_plan(a_plan())
    rec.log_utterance("robot", "OK, I will put the cup to the right of the plate.")
    rec.log_scene(SCENE, ARM, 0.5)
    rec.log_image(np.zeros((24, 32, 3), np.uint8))
    rec.log_audio("robot", "Done.", np.zeros(160, np.int16))
    rec.log_model(MODEL)
    rec.close()


def test_it_takes_models_before_any_plan_or_scene(subject: Subject) -> None:
    subject.recorder.log_model(MODEL)  # a session opened on a memory that already knows right_of
    subject.recorder.log_model(ModelView("between", 1, (("demonstrations", "1"),), where="as taught for plate + bowl"))
    subject.recorder.close()


def test_it_takes_a_plan_without_candidates_and_a_model_with_nothing_learned(subject: Subject) -> None:
    subject.recorder.log_plan(no_model_plan())
    subject.recorder.log_model(NOTHING_LEARNED)
    subject.recorder.close()


def test_it_leaves_the_views_as_they_were_given(subject: Subject) -> None:
    plan = a_plan()
    before = {k: np.array(getattr(plan, k), copy=True) for k in ("candidates", "scores", "chosen", "distribution", "densities")}
    subject.recorder.log_plan(plan)
    subject.recorder.log_model(MODEL)
    subject.recorder.close()
    for k, v in before.items():
        np.testing.assert_array_equal(getattr(plan, k), v, err_msg=k)
    assert MODEL.rows == ROWS


def test_closing_twice_is_harmless(subject: Subject) -> None:
    subject.recorder.close()
    subject.recorder.close()


def test_what_it_keeps_of_a_model_is_the_domains_words_and_numbers(keeping: Subject) -> None:
    keeping.recorder.log_model(MODEL)
    keeping.recorder.log_model(NOTHING_LEARNED)
    assert keeping.kept_models is not None
    assert keeping.kept_models() == [(MODEL.where, ROWS), (None, NOTHING_LEARNED.rows)]
