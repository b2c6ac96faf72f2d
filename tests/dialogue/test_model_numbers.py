"""A learned model's numbers agree in every output: the reply, `memory show`, /models and the recording.

A real session (pybullet, spaCy, rerun) learns "between" and "right of" from two demonstrations
each, for both learners; then the four outputs are read back as a person would see them.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import rerun as rr

from agent.dialogue.meta import one_decimal, whole
from app.session import SessionOptions, world_action
from app.cli import main
from app.compose import SessionDriver
from tests.dialogue.conftest import SCRIPTS
from tests.dialogue.rrd import blueprint_views, columns, scalars

LESSONS = {  # relation -> (command, two places the person shows), on tests/dialogue/scripts/between.json
    "between": ("put the cup between the plate and the bowl", ((0.1525, 0.05), (0.14, 0.02))),
    "right_of": ("put the cup to the right of the plate", ((0.15, 0.06), (0.16, 0.02))),
}
QUESTIONS = {"between": "what does 'between' mean?", "right_of": "what does 'right of' mean?"}


@pytest.fixture(scope="module", params=["default", "paper"])
def outputs(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory, understander) -> dict:
    tmp = tmp_path_factory.mktemp(f"numbers-{request.param}")
    memory, record = tmp / "memory.sqlite", tmp / "session.rrd"
    options = SessionOptions(scene=str(SCRIPTS / "between.json"), memory=str(memory), record=str(record),
                             learner=request.param)
    rr.set_strict_mode(True)
    try:
        driver = SessionDriver(options, understander=understander)
        try:
            replies, models = _teach_and_ask(driver)
        finally:
            driver.close()
    finally:
        rr.set_strict_mode(False)
    return {"learner": request.param, "memory": memory, "record": record, "replies": replies, "models": models,
            "cols": columns(record)}


def _teach_and_ask(driver: SessionDriver) -> tuple[dict[str, str], list[str]]:
    for command, places in LESSONS.values():
        for x, y in places:
            world_action(driver.session, "/move cup 0.30 -0.30")  # away from where it is shown
            driver.say(command)  # asked to be shown, or done by the robot and corrected
            cue = "put it here" if driver.session.dialogue.current.value == "wait_for_cue" else "no, put it here"
            world_action(driver.session, f"/move cup {x} {y}")
            assert any("a bit better" in r for r in driver.say(cue)), command
    replies = {rel: " ".join(driver.say(q)) for rel, q in QUESTIONS.items()}
    return replies, world_action(driver.session, "/models")


def panel_rows(cols: dict, relation: str) -> list[tuple[str, str]]:
    """The rows of the relation's newest model panel (a markdown table), without the count."""
    text = cols[f"/model/{relation}/summary"]["TextDocument:text"][-1][0]
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in text.splitlines() if line.startswith("| ")]
    return [(what, value) for what, value in cells if what and what != "demonstrations"]


def text_rows(lines: list[str], header: str) -> list[tuple[str, str]]:
    """The "    what: value" lines after the line starting with `header`, up to the next unindented line."""
    start = next(i for i, line in enumerate(lines) if line.startswith(header))
    rows = []
    for line in lines[start + 1:]:
        if not line.startswith("    "):
            break
        if ": " in line:
            what, value = line.strip().split(": ", 1)
            rows.append((what, value))
    return rows


def memory_show(path: Path, capsys: pytest.CaptureFixture[str]) -> list[str]:
    capsys.readouterr()
    assert main(["memory", "--memory", str(path), "show"]) == 0
    return capsys.readouterr().out.splitlines()


def numbers(value: str) -> list[float]:
    return [float(v) for v in re.findall(r"-?\d+(?:\.\d+)?", value)]


@pytest.mark.parametrize("relation", sorted(LESSONS))
def test_memory_show_models_and_the_recording_show_the_same_rows(outputs: dict, relation: str, capsys) -> None:
    phrase = {"between": "between", "right_of": "right of"}[relation]
    recorded = panel_rows(outputs["cols"], relation)
    assert recorded, "the recording has a model panel"
    assert text_rows(memory_show(outputs["memory"], capsys), f"{relation} (") == recorded
    assert text_rows(outputs["models"], f"'{phrase}'") == recorded


@pytest.mark.parametrize("relation", sorted(LESSONS))
def test_the_reply_says_the_numbers_the_tables_show(outputs: dict, relation: str) -> None:
    rows = dict(panel_rows(outputs["cols"], relation))
    reply = outputs["replies"][relation]
    distance_row = next(k for k in rows if k.startswith(("gap", "distance")))
    distance, *spread = numbers(rows[distance_row])
    said = re.search(r"about (-?\d+) cm", reply)
    assert said is not None and int(said.group(1)) == whole(distance), (reply, rows)
    assert ("leave a gap" in reply) == distance_row.startswith("gap")
    give_or_take = re.search(r"give or take (\d+) cm", reply)
    if spread and whole(spread[0]) >= 1:
        assert give_or_take is not None and int(give_or_take.group(1)) == whole(spread[0]), (reply, rows)
    else:
        assert give_or_take is None, (reply, rows)
    within = re.search(r"within about (\d+)°", reply)
    if within is not None:
        assert int(within.group(1)) == max(1, whole(numbers(rows["angular spread"])[0])), (reply, rows)


@pytest.mark.parametrize("relation", sorted(LESSONS))
def test_the_recordings_plots_are_the_tables_numbers_unrounded(outputs: dict, relation: str) -> None:
    rows = dict(panel_rows(outputs["cols"], relation))
    distance_row = next(k for k in rows if k.startswith(("gap", "distance")))
    plotted = scalars(outputs["cols"], f"/model/{relation}/cm/radius")[-1]
    assert one_decimal(plotted) == rows[distance_row].split()[0]


def test_the_default_learners_one_reference_model_is_a_gap_and_several_are_from_the_middle(outputs: dict) -> None:
    gap = outputs["learner"] == "default"
    assert any(k == "gap between the objects" for k, _ in panel_rows(outputs["cols"], "right_of")) == gap
    assert panel_rows(outputs["cols"], "between")[0][0] == "distance from the middle of the reference objects"


def test_a_session_on_a_taught_memory_shows_its_models_from_the_first_step(outputs: dict, tmp_path: Path,
                                                                            understander) -> None:
    record = tmp_path / "again.rrd"
    options = SessionOptions(scene=str(SCRIPTS / "between.json"), memory=str(outputs["memory"]), record=str(record),
                             learner=outputs["learner"])
    SessionDriver(options, understander=understander).close()  # opened and closed: nothing said
    views = blueprint_views(record)
    assert ("TextDocument", "/model/between/summary") in views and ("TextDocument", "/model/right_of/summary") in views
    cols = columns(record)
    assert panel_rows(cols, "between") == panel_rows(outputs["cols"], "between")
