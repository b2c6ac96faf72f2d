"""Put back and goodbye among other words (issue 30, nlu/acts.py): the request that acts decides."""

from __future__ import annotations

from agent.core.outcomes import Cue, GroundedCommand, NluError, Request
from nlu.acts import acting

SAID_ALONE = {"bye": "goodbye", "goodbye": "goodbye", "put it back": "put_back", "undo that move": "undo",
              "thanks": "thanks", "no": "no"}


def request_of(text: str) -> str | None:
    return SAID_ALONE.get(text.strip().lower())


def test_a_put_back_clause_wins_over_the_undo_said_before_it() -> None:
    assert acting("no, undo that move, put it back", Request("undo"), request_of) == Request("put_back")


def test_a_goodbye_clause_wins_over_thanks_a_cue_or_an_error() -> None:
    for outcome in (Request("thanks"), Cue(), NluError("not_understood", "?")):
        assert acting("thanks, bye", outcome, request_of) == Request("goodbye")


def test_clauses_joined_by_and_are_clauses_too() -> None:
    assert acting("undo that move and put it back", Request("undo"), request_of) == Request("put_back")


def test_a_command_is_never_replaced() -> None:
    command = GroundedCommand("cup", "left_of", ("plate",))
    assert acting("put the cup left of the plate, bye", command, request_of) is command


def test_without_an_acting_clause_the_outcome_stands() -> None:
    assert acting("no, thanks", Request("thanks"), request_of) == Request("thanks")


def test_goodbye_goes_before_put_back() -> None:
    assert acting("put it back, bye", NluError("not_understood", "?"), request_of) == Request("goodbye")


def test_a_plain_request_the_patterns_read_whole_stands_where_nothing_was_understood() -> None:
    said = {"cancel": "cancel"}
    outcome = acting("cancel", NluError("not_understood", "?"), said.get, frozenset({"cancel"}))
    assert outcome == Request("cancel")
    assert acting("cancel", NluError("unknown_object", "?"), said.get, frozenset({"cancel"})) == \
        NluError("unknown_object", "?")
