"""The spoken test set (tests/data/speech/): what each recording says and what it must be understood as.

Pure: `judge` compares what the robot made of a transcript (the NLU's outcome, the meta
intent, the yes/no answer) with the expectation, so the benchmark and the tests score alike.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from agent.core.outcomes import Cue, GroundedCommand, Outcome, Request
from agent.core.paths import ROOT
from voice.errors import AudioError

SET_DIR = ROOT / "tests" / "data" / "speech"
VOICES = ("joe", "joe-slow", "slt", "rms")
"""Three speakers: piper's "joe" (and "joe-slow", the same speaker slower), flite's "slt" (female) and
"rms" (male). Choices (the language model, the confidence threshold, the front end, the warps, the
decoding settings) were made on "joe"; "joe-slow", "slt" and "rms" are held out."""
HELD_OUT = ("joe-slow", "slt", "rms")
CONDITIONS = ("clean", "snr20", "snr10")


@dataclass(frozen=True)
class Expected:
    id: str
    kind: str
    """"command", "cue", "correction", "meta", "yes", "no"."""
    detail: str
    """The relation id of a command, the intent of a meta question; "" otherwise."""
    target: str
    references: tuple[str, ...]
    text: str

    def recording(self, voice: str, condition: str, directory: Path = SET_DIR) -> Path:
        return directory / voice / condition / f"{self.id}.wav"


def load_set(directory: Path = SET_DIR) -> list[Expected]:
    """The rows of utterances.tsv; a malformed row raises naming its line."""
    rows = []
    path = directory / "utterances.tsv"
    for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if not line.strip() or line.startswith("#"):
            continue
        cols = line.split("\t")
        if len(cols) != 6:
            raise AudioError(f"{path}:{i}: expected 6 tab-separated fields, got {len(cols)}")
        uid, kind, detail, target, refs, text = cols
        rows.append(Expected(uid, kind, detail, target, tuple(r for r in refs.split(",") if r), text))
    return rows


def judge(e: Expected, outcome: Outcome | None) -> bool:
    """Was the utterance understood as meant? (yes, no and the other requests are the NLU's Request outcomes.)"""
    if e.kind == "no":  # "cancel" answers a question no, as the dialogue takes it
        return isinstance(outcome, Request) and outcome.request in ("no", "cancel")
    if e.kind in ("yes", "meta"):
        return isinstance(outcome, Request) and outcome.request == (e.detail if e.kind == "meta" else e.kind)
    if e.kind == "command":
        return (isinstance(outcome, GroundedCommand) and outcome.relation == e.detail and outcome.target == e.target
                and tuple(outcome.references) == e.references)
    return isinstance(outcome, Cue) and outcome.correction == (e.kind == "correction")


def would_move(outcome: Outcome | None) -> bool:
    """Would the robot act on this (plan and move an object) if it did not ask back?"""
    return isinstance(outcome, GroundedCommand)
