from __future__ import annotations

import pytest

from agent.core.outcomes import Cue
from nlu.cues import CueSpotter, normalise
from nlu.templates import Templates

T = Templates.load()
SPOTTER = CueSpotter.from_patterns(T.cue_patterns, T.correction_patterns, T.homophones)


@pytest.mark.parametrize("text", ["Put it here.", "like THIS", "there you go!", "I'm done", "this is the spot",
                                  "put it there", "over there", "done, thank you"])
def test_cue_phrases_are_spotted(text):
    assert SPOTTER.spot(text) == Cue(correction=False)


@pytest.mark.parametrize("text", ["No, put it here.", "nope... like this", "not there, here", "Wrong! It goes here"])
def test_corrections_are_spotted(text):
    assert SPOTTER.spot(text) == Cue(correction=True)


@pytest.mark.parametrize("text", ["put the cup to the right of the plate", "where is the cup", "nothing",
                                  "thereafter", "hereby"])
def test_other_utterances_are_not_cues(text):
    assert SPOTTER.spot(text) is None


@pytest.mark.parametrize("text", ["hello there", "is there a cup", "what have you done", "hi there robot"])
def test_there_and_done_are_cues_only_as_placement_phrases(text):
    """A greeting or a question while the robot waits must not end a demonstration."""
    assert SPOTTER.spot(text) is None


@pytest.mark.parametrize("text", ["that's it", "thats it", "THAT'S IT!", "we're done", "I've put it there"])
def test_contractions_are_cues_with_or_without_the_apostrophe(text):
    assert SPOTTER.spot(text) == Cue(correction=False)


@pytest.mark.parametrize("text", ["not quite", "No, not quite.", "that's not quite right"])
def test_not_quite_is_a_correction(text):
    assert SPOTTER.spot(text) == Cue(correction=True)


def test_keywords_match_whole_words_only():
    assert SPOTTER.spot("undone") is None and SPOTTER.spot("done") == Cue()


def test_normalise_keeps_apostrophes_and_drops_punctuation():
    assert normalise("  No, I'm DONE!! ") == "no i'm done"
