"""Scripted conversations: utterances, world actions and expectations in a small line format.

    # a comment                      blank lines and comments are ignored
    @cue optional                    header (issue 26): as --no-cue, the robot watches for a demonstration's
                                     end and learns without "put it here" (default: the cue is required)
    @scene breakfast                 header directives (before the first step): @scene NAME|FILE, @seed N,
                                     @learner default|paper (the test suite's default is the library's, paper),
                                     @confirmations on|off ("Like this?" where unsure; default off)
                                     @transfer on|off (borrowing models between relations; default off)
    > put the cup right of the plate  the person says something
    ~ speech/put-cup.wav             the person says what this recording holds (path relative to the
                                     script); the transcript is handled as heard, so a command is
                                     read back and waits for "yes" / "no" (docs/speech.md)
    /move cup 0.3 0.1                a world action, as in `spatial-teach chat` (/demo, /scene, /models ...)
    /wait 2                          2 seconds pass (the "wait 2 s" step): physics runs while the robot
                                     watches; with @cue optional, its replies to a demonstration it saw
                                     end are the step's replies (as after any action that moves things)
    /restart                         close the session and open a new one on the same memory file
    ? reply ~ REGEX                  a robot reply of the last step matches (case-insensitive search)
    ? reply !~ REGEX                 no robot reply of the last step matches
    ? state wait_for_cue             the dialogue is in this state
    ? near cup 0.3 0.1 0.02          the object's centre is within 0.02 m of (0.3, 0.1) on the table
    ? demonstrations right_of 1      the memory holds this many demonstrations of the relation
    ? grounded error unknown_object  the NLU's result for the last utterance: command [RELATION], cue, or
                                     error [CODE] (formats.md kinds and codes); "request" for a request
                                     (greeting, undo, holds, ...)
    ? ended                          the person ended the chat ("bye", issue 30): as after /quit, nothing
                                     after it is heard (a later utterance or action fails the script,
                                     but /restart, a new chat on the same memory)

Parsing is pure (`parse_script`); `run_script` drives any `ScriptSession` and stops at the
first expectation that fails, returning a readable diff of expected against actual.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Protocol

import numpy as np

from agent.core.defaults import LEARNER_NAMES
from agent.core.errors import FormatError
from agent.core.formats import Where, decode_text, read_bytes

EXPECTATIONS = ("reply", "state", "near", "demonstrations", "grounded", "ended")
ACTIONS = ("/move", "/demo", "/drag", "/wait", "/scene", "/models", "/restart", "/help")


@dataclass(frozen=True)
class Step:
    line: int
    kind: str
    """"say" | "hear" | "action" | "expect"."""
    text: str
    """The utterance, the action line, or the expectation (without its leading "? ")."""


@dataclass(frozen=True)
class Script:
    steps: tuple[Step, ...]
    scene: str | None = None
    seed: int | None = None
    path: str | None = None
    learner: str | None = None
    """@learner: the learner the script is written for (None: whoever runs it chooses)."""
    confirmations: bool | None = None
    """@confirmations on|off: whether the robot asks "Like this?" where unsure (None: off, unless the runner says)."""
    transfer: bool = False
    """@transfer on: the session borrows models between relations (SessionOptions.transfer)."""
    cue_optional: bool = False
    """@cue optional: the script runs as `--no-cue` (issue 26)."""


def parse_script(text: str, path: str | None = None) -> Script:
    """A Script from its text; a malformed line raises FormatError naming it."""
    steps: list[Step] = []
    scene: str | None = None
    seed: int | None = None
    learner: str | None = None
    confirmations: bool | None = None
    transfer = False
    cue_optional = False
    for i, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if line.startswith("@"):
            if steps:
                raise FormatError("directives must come before the first step", path, i, "directive")
            name, _, value = line[1:].partition(" ")
            value = value.strip()
            if name == "scene" and value:
                scene = value
            elif name == "seed" and re.fullmatch(r"\d+", value):
                seed = int(value)
            elif name == "learner" and value in LEARNER_NAMES:
                learner = value
            elif name == "confirmations" and value in ("on", "off"):
                confirmations = value == "on"
            elif name == "transfer" and value in ("on", "off"):
                transfer = value == "on"
            elif name == "cue" and value in ("optional", "required"):
                cue_optional = value == "optional"
            else:
                raise FormatError(f"unknown directive {line!r} (expected @scene NAME, @seed N, @learner "
                                  f"{'|'.join(LEARNER_NAMES)}, @confirmations on|off, @transfer on|off "
                                  "or @cue optional|required)", path, i, "directive")
        elif line.startswith(">"):
            utterance = line[1:].strip()
            if not utterance:
                raise FormatError("an utterance line needs text after '>'", path, i, "utterance")
            steps.append(Step(i, "say", utterance))
        elif line.startswith("~"):
            recording = line[1:].strip()
            if not recording.lower().endswith(".wav"):
                raise FormatError("a heard line names a WAV file: '~ FILE.wav'", path, i, "recording")
            steps.append(Step(i, "hear", recording))
        elif line.startswith("/"):
            if line.split()[0] not in ACTIONS:
                raise FormatError(f"unknown action {line.split()[0]!r} (expected one of {', '.join(ACTIONS)})", path, i, "action")
            args = line.split()[1:]
            if line.split()[0] == "/move" and (len(args) < 3 or not all(_is_number(w) for w in args[-2:])):
                raise FormatError("expected '/move OBJECT X Y'", path, i, "action")
            if line.split()[0] == "/wait" and (len(args) != 1 or not _is_number(args[0]) or not 0 <= float(args[0]) <= 60):
                raise FormatError("expected '/wait SECONDS' (0 to 60)", path, i, "action")
            steps.append(Step(i, "action", line))
        elif line.startswith("?"):
            body = line[1:].strip()
            _check_expectation(body, path, i)
            steps.append(Step(i, "expect", body))
        else:
            raise FormatError("a line starts with '>', '~', '/', '?', '@' or '#'", path, i, "line")
    return Script(tuple(steps), scene, seed, path, learner, confirmations, transfer, cue_optional)


def read_script(path: str | Path) -> Script:
    """A script file; unreadable or non-UTF-8 files are FormatErrors naming the line."""
    return parse_script(decode_text(read_bytes(path), Where(str(path))), str(path))


def _check_expectation(body: str, path: str | None, line: int) -> None:
    kind, _, rest = body.partition(" ")
    words = rest.split()
    if kind == "reply":
        m = re.fullmatch(r"(!?~)\s*(.+)", rest.strip())
        if not m:
            raise FormatError("expected '? reply ~ REGEX' or '? reply !~ REGEX'", path, line, "reply")
        try:
            re.compile(m.group(2))
        except re.error as e:
            raise FormatError(f"bad regular expression: {e}", path, line, "reply") from None
    elif kind == "state":
        if len(words) != 1:
            raise FormatError("expected '? state NAME'", path, line, "state")
    elif kind == "near":
        if len(words) < 4 or not all(_is_number(w) for w in words[-3:]):
            raise FormatError("expected '? near OBJECT X Y TOLERANCE'", path, line, "near")
    elif kind == "demonstrations":
        if len(words) != 2 or not re.fullmatch(r"[0-9]+", words[1]):  # not isdigit(): "²" is a digit
            raise FormatError("expected '? demonstrations RELATION N'", path, line, "demonstrations")
    elif kind == "ended":
        if words:
            raise FormatError("expected '? ended'", path, line, "ended")
    elif kind == "grounded":
        if not 1 <= len(words) <= 2 or words[0] not in ("command", "cue", "error", "request"):
            raise FormatError("expected '? grounded command|cue|error|request [RELATION|CODE|REQUEST]'", path, line, "grounded")
    else:
        raise FormatError(f"unknown expectation {kind!r} (expected one of {', '.join(EXPECTATIONS)})", path, line, "expectation")


def _is_number(word: str) -> bool:
    try:
        float(word)
    except ValueError:
        return False
    return True


# --- running ---------------------------------------------------------------------------------------


class ScriptSession(Protocol):
    """What the runner needs of a session (app.session.Session, driven by app.compose.SessionDriver)."""

    def say(self, text: str) -> list[str]: ...
    def act(self, line: str) -> tuple[list[str], list[str]]:
        """(what the world answers, the robot's replies to an end it saw meanwhile)."""
        ...
    def state(self) -> str: ...
    def position(self, name: str) -> np.ndarray: ...
    def demonstrations(self, relation: str) -> int:
        """How many demonstrations the memory holds; KeyError for a relation it does not know."""
        ...
    def grounded(self) -> tuple[str, str | None]:
        """The last utterance's (kind, relation or error code); ("request", name) for requests."""
        ...
    def hear(self, recording: Path) -> tuple[str, list[str]]:
        """The person says what a WAV file holds: (the transcript, the robot's replies)."""
        ...
    def ended(self) -> bool:
        """The person said goodbye: the chat is over, as after /quit."""
        ...


@dataclass
class ScriptResult:
    ok: bool
    transcript: list[str] = field(default_factory=list)
    """"person: ...", "robot: ..." and action lines, in order."""
    failure: str | None = None
    """The failed expectation as a diff (expected vs actual) with its script line."""


def run_script(script: Script, session: ScriptSession, echo: Callable[[str], None] | None = None) -> ScriptResult:
    """Play the script; stop at the first failed expectation."""
    result = ScriptResult(True)
    last: list[str] = []

    def note(line: str) -> None:
        result.transcript.append(line)
        if echo is not None:
            echo(line)

    ended_at: int | None = None
    for step in script.steps:
        if step.kind == "action" and step.text.split()[0] == "/restart":
            ended_at = None  # a new chat on the same memory
        if step.kind != "expect" and ended_at is not None:
            where = f"{script.path or '<script>'}:{step.line}"
            result.ok = False
            result.failure = f"{where}: the chat ended at line {ended_at} (goodbye), as /quit ends it: nothing after it is heard\n"
            return result
        if step.kind == "say":
            note(f"person: {step.text}")
            last = session.say(step.text)
            for r in last:
                note(f"robot: {r}")
            ended_at = step.line if session.ended() else None
        elif step.kind == "hear":
            recording = Path(script.path).parent / step.text if script.path else Path(step.text)
            text, last = session.hear(recording)
            note(f"person (heard {step.text}): {text}")
            for r in last:
                note(f"robot: {r}")
            ended_at = step.line if session.ended() else None
        elif step.kind == "action":
            note(step.text)
            lines, replies = session.act(step.text)
            for out in lines:
                note(out)
            for r in replies:
                note(f"robot: {r}")
            last = lines + replies  # an expectation reads both: "(there is no pending task ...)" is the world's answer
        else:
            failure = _expect(step.text, session, last)
            if failure is not None:
                where = f"{script.path or '<script>'}:{step.line}"
                result.ok = False
                result.failure = f"{where}: expectation failed: ? {step.text}\n{failure}"
                return result
    return result


def _expect(body: str, session: ScriptSession, replies: list[str]) -> str | None:
    """None if the expectation holds, else a diff of expected (-) and actual (+)."""
    kind, _, rest = body.partition(" ")
    if kind == "reply":
        negate, pattern = rest.strip().startswith("!~"), rest.strip().lstrip("!~").strip()
        hits = [r for r in replies if re.search(pattern, r, re.IGNORECASE)]
        if negate and hits:
            return "- robot: (no reply matching /{}/)\n".format(pattern) + "".join(f"+ robot: {r}\n" for r in hits)
        if not negate and not hits:
            actual = "".join(f"+ robot: {r}\n" for r in replies) or "+ (the robot said nothing)\n"
            return f"- robot: (a reply matching /{pattern}/)\n{actual}"
        return None
    words = rest.split()
    if kind == "ended":
        return None if session.ended() else "- the chat ended (goodbye)\n+ the chat goes on\n"
    if kind == "state":
        state = session.state()
        return None if state == words[0] else f"- state {words[0]}\n+ state {state}\n"
    if kind == "near":
        name = " ".join(words[:-3])
        x, y, tol = (float(w) for w in words[-3:])
        try:
            p = session.position(name)
        except KeyError:
            return f"- {name} near ({x}, {y})\n+ there is no object called '{name}'\n"
        d = float(np.hypot(p[0] - x, p[1] - y))
        if d <= tol:
            return None
        return f"- {name} within {tol} m of ({x}, {y})\n+ {name} at ({p[0]:.3f}, {p[1]:.3f}), {d:.3f} m away\n"
    if kind == "demonstrations":
        try:
            n = session.demonstrations(words[0])
        except KeyError:
            return f"- {words[1]} demonstrations of {words[0]}\n+ there is no relation called '{words[0]}'\n"
        return None if n == int(words[1]) else f"- {words[1]} demonstrations of {words[0]}\n+ {n} demonstrations of {words[0]}\n"
    if kind == "grounded":
        got_kind, detail = session.grounded()
        want = f"{words[0]} {words[1]}" if len(words) > 1 else words[0]
        got = f"{got_kind} {detail}" if len(words) > 1 and detail else got_kind
        return None if got == want else f"- grounded {want}\n+ grounded {got_kind} {detail or ''}".rstrip() + "\n"
    raise AssertionError(f"unchecked expectation {kind!r}")  # parse_script rejects these
