"""Reading back a heard command before acting on it: the yes/no answers (templates/speech.txt).

A recogniser's errors are often confident wrong commands; a command that was heard (not
typed) would move an object, so the robot first asks "You want the cup right of the plate?"
and acts only on a yes. The answers are the "yes:" and "no:" lines of templates/speech.txt,
the same file the recognisers' language model learns them from.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from agent.core.paths import templates_dir
from agent.core.template_files import normalise as _normal


@lru_cache(maxsize=4)
def _answers(path: Path) -> dict[str, frozenset[str]]:
    out: dict[str, set[str]] = {"yes": set(), "no": set()}
    for raw in path.read_text(encoding="utf-8").splitlines():
        tag, _, phrase = raw.strip().partition(":")
        if tag in out and phrase.strip():
            out[tag].add(_normal(phrase))
    return {k: frozenset(v) for k, v in out.items()}


def answer(text: str, path: Path | None = None) -> str | None:
    """"yes", "no", or None when `text` is neither (then it is heard as a new utterance)."""
    said = _normal(text)
    for kind, phrases in _answers(path or templates_dir() / "speech.txt").items():
        if said in phrases:
            return kind
    return None
