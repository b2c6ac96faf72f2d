"""The scripted-conversation format: parsing (with line-numbered errors) and the runner's verdicts."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

from agent.core.errors import FormatError
from app.script import Step, parse_script, run_script


def test_every_kind_of_line_is_parsed() -> None:
    script = parse_script("# c\n@scene simple\n@seed 3\n@learner default\n\n> hello there\n/move cereal box 0.1 0.2\n"
                          "? state idle\n")
    assert script.scene == "simple" and script.seed == 3 and script.learner == "default"
    assert script.steps == (Step(6, "say", "hello there"), Step(7, "action", "/move cereal box 0.1 0.2"),
                            Step(8, "expect", "state idle"))


def test_confirmations_are_off_unless_the_script_says_on() -> None:
    assert parse_script("> hello\n").confirmations is None
    assert parse_script("@confirmations on\n> hello\n").confirmations is True
    assert parse_script("@confirmations off\n> hello\n").confirmations is False


@pytest.mark.parametrize("text, line, fieldname", [
    ("> a\n? weather sunny\n", 2, "expectation"),
    ("> a\n? reply ~ (\n", 2, "reply"),
    ("> a\n? near cup 0.1 0.2\n", 2, "near"),
    ("> a\n? demonstrations right_of many\n", 2, "demonstrations"),
    ("> a\n? grounded maybe\n", 2, "grounded"),
    ("/fly away\n", 1, "action"),
    ("/move cup\n", 1, "action"),
    ("/move cup left 0.1\n", 1, "action"),
    ("hello\n", 1, "line"),
    (">\n", 1, "utterance"),
    ("> a\n@scene simple\n", 2, "directive"),
    ("@colour red\n", 1, "directive"),
    ("@seed -1\n", 1, "directive"),
    ("@learner clever\n", 1, "directive"),
    ("@confirmations maybe\n", 1, "directive"),
])
def test_a_malformed_line_is_named(text: str, line: int, fieldname: str) -> None:
    with pytest.raises(FormatError) as e:
        parse_script(text, "s.txt")
    assert (e.value.path, e.value.line, e.value.field) == ("s.txt", line, fieldname)


@dataclass
class Canned:
    """A ScriptSession that says what it is told to (for the runner's logic only)."""

    replies: dict[str, list[str]]
    where: dict[str, tuple[float, float]] = field(default_factory=lambda: {"cup": (0.3, 0.1)})
    said: list[str] = field(default_factory=list)

    def say(self, text: str) -> list[str]:
        self.said.append(text)
        return self.replies.get(text, [])

    def act(self, line: str) -> tuple[list[str], list[str]]:
        return [f"(did {line})"], []

    def state(self) -> str:
        return "wait_for_cue"

    def position(self, name: str) -> np.ndarray:
        return np.array([*self.where[name], 0.05])

    def demonstrations(self, relation: str) -> int:
        if relation not in ("right_of", "left_of"):
            raise KeyError(relation)
        return 2 if relation == "right_of" else 0

    def grounded(self) -> tuple[str, str | None]:
        return "command", "right_of"

    def ended(self) -> bool:
        return "bye" in self.said


def verdict(body: str, replies: list[str] | None = None) -> str | None:
    session = Canned({"go": replies if replies is not None else ["I am sorry.", "Done."]})
    return run_script(parse_script(f"> go\n{body}\n", "t.txt"), session).failure


@pytest.mark.parametrize("body", [
    "? reply ~ ^done", "? reply !~ thanks", "? state wait_for_cue", "? near cup 0.31 0.1 0.02",
    "? demonstrations right_of 2", "? grounded command", "? grounded command right_of",
])
def test_expectations_that_hold_pass(body: str) -> None:
    assert verdict(body) is None


@pytest.mark.parametrize("body, diff", [
    ("? reply ~ thanks", "- robot: (a reply matching /thanks/)\n+ robot: I am sorry.\n+ robot: Done.\n"),
    ("? reply !~ sorry", "- robot: (no reply matching /sorry/)\n+ robot: I am sorry.\n"),
    ("? state idle", "- state idle\n+ state wait_for_cue\n"),
    ("? near cup 0.0 0.1 0.02", "- cup within 0.02 m of (0.0, 0.1)\n+ cup at (0.300, 0.100), 0.300 m away\n"),
    ("? near plate 0 0 0.1", "- plate near (0.0, 0.0)\n+ there is no object called 'plate'\n"),
    ("? demonstrations left_of 1", "- 1 demonstrations of left_of\n+ 0 demonstrations of left_of\n"),
    ("? demonstrations rigth_of 0", "- 0 demonstrations of rigth_of\n+ there is no relation called 'rigth_of'\n"),
    ("? grounded error unknown_object", "- grounded error unknown_object\n+ grounded command right_of\n"),
])
def test_a_failed_expectation_reads_as_a_diff(body: str, diff: str) -> None:
    assert verdict(body) == f"t.txt:2: expectation failed: {body}\n{diff}"


def test_silence_is_reported_as_such() -> None:
    assert verdict("? reply ~ x", replies=[]).endswith("+ (the robot said nothing)\n")  # type: ignore[union-attr]  # a failing check has a verdict


def test_the_runner_stops_at_the_first_failure_and_keeps_the_transcript() -> None:
    session = Canned({"a": ["one"], "b": ["two"]})
    result = run_script(parse_script("> a\n? reply ~ two\n> b\n"), session)
    assert not result.ok and session.said == ["a"]
    assert result.transcript == ["person: a", "robot: one"]


def test_action_output_is_what_reply_expectations_see() -> None:
    result = run_script(parse_script("/demo\n? reply ~ did /demo\n"), Canned({}))
    assert result.ok and result.transcript == ["/demo", "(did /demo)"]


def test_nothing_after_goodbye_is_heard() -> None:
    session = Canned({"bye": ["Goodbye!"]})
    result = run_script(parse_script("> bye\n? ended\n? reply ~ ^Goodbye\n> go\n", "t.txt"), session)
    assert not result.ok and "t.txt:4: the chat ended at line 1" in (result.failure or "")
    assert session.said == ["bye"]


def test_an_ended_chat_is_expected_with_ended() -> None:
    assert run_script(parse_script("> bye\n? ended\n", "t.txt"), Canned({})).ok
    assert "the chat goes on" in (run_script(parse_script("> go\n? ended\n", "t.txt"), Canned({})).failure or "")
