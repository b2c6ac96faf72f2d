"""Put back and goodbye said among other words (issue 30): the request that acts decides.

"no, undo that move, put it back", "thanks, that's all, bye", "all done, goodbye", "put it back,
that's not right": a clause that is itself a put_back or goodbye request (its patterns in
templates/requests.toml, matched whole, as a request said alone is) decides the utterance over
the courtesy, undo, cue or error said around it, never over a command. Pure: the caller matches.
"""

from __future__ import annotations

import re
from typing import Callable

from agent.core.outcomes import GroundedCommand, NluError, Outcome, Request

ACTING = ("goodbye", "put_back")
"""In order of precedence: a goodbye ends the chat whatever else was said (as /quit would)."""
_CLAUSE_END = re.compile(r"\s*[,.;:!?]+\s*|\s+[-–—]+\s+|\s+(?:and then|and|then)\s+", re.IGNORECASE)


def acting(text: str, outcome: Outcome, request_of: Callable[[str], str | None],
           plain: frozenset[str] = frozenset()) -> Outcome:
    """`outcome`, or the acting request a clause of `text` makes (`request_of`: the request a
    text said alone makes, or None). And where the reading understood nothing, a request without
    arguments (`plain`) that the patterns read in the whole utterance ("cancel")."""
    if isinstance(outcome, GroundedCommand) or (isinstance(outcome, Request) and outcome.request in ACTING):
        return outcome
    if isinstance(outcome, NluError) and outcome.error == "not_understood":
        whole = request_of(text)
        if whole in plain:
            return Request(whole)
    clauses = [c for c in _CLAUSE_END.split(text) if any(ch.isalnum() for ch in c)]
    said = {request_of(c) for c in (clauses if len(clauses) > 1 else [text])}
    found = next((code for code in ACTING if code in said), None)
    return Request(found) if found is not None else outcome
