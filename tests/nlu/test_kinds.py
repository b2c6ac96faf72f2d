"""The utterance kind (issue 30): a trained classifier over the whole utterance decides command, cue,
request (with its code) or no instruction; the request's arguments are read by its patterns
anywhere in the utterance or from the NER's roles."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agent.core.outcomes import REQUESTS, Cue, GroundedCommand, NluError, Request
from agent.core.paths import templates_dir
from nlu import pipeline
from nlu.kinds import FRAMED, KINDS, KindTemplates, kind_text, synthesise_kinds
from nlu.requests import RequestGrammar
from nlu.templates import Templates

from .conftest import SCENE

TABLE = ["cup", "plate", "fork", "knife", "jar", "can"]


def test_the_classifier_reads_lower_case_words_between_a_start_and_an_end_word():
    assert kind_text("Brilliant, that's GREAT!") == "xxbos brilliant thats great xxeos"
    assert kind_text("Please undo that, please.") == "xxbos undo that xxeos"
    assert kind_text("is it left of the plate?") == "xxbos is it left of the plate ? xxeos"


def test_kind_sentences_are_the_same_for_the_same_seed_and_cover_every_kind():
    t, k = Templates.load(), KindTemplates.load(templates_dir())
    first = synthesise_kinds(t, k, 600, np.random.default_rng([0, 3]))
    assert first == synthesise_kinds(t, k, 600, np.random.default_rng([0, 3]))
    assert {kind for _, kind in first} == set(KINDS)


def test_every_request_the_classifier_tells_apart_has_patterns_to_learn_it_from():
    k = KindTemplates.load(templates_dir())
    assert all(k.patterns[r] for r in REQUESTS if r not in FRAMED)
    assert set(REQUESTS) - set(FRAMED) == set(KINDS) - {"command", "cue", "other"}


def test_the_shipped_model_has_the_kind_classifier_with_every_kind(understander):
    classify = pipeline.kind_classifier(understander._nlp)
    assert classify is not None
    scores = classify("thank you")
    assert set(scores) == set(KINDS) and abs(sum(scores.values()) - 1.0) < 1e-4


HEARD = [
    ("brilliant, thank you so much", Request("thanks")),
    ("please drop that task", Request("cancel")),
    ("wait, stop that", Request("cancel")),
    ("okay that's enough, never mind", Request("cancel")),
    ("which commands do you take?", Request("help")),
    ("what would you say 'in front of' means", Request("what_means", relation="in_front_of")),
    ("would you agree the fork is left of the knife?",
     Request("holds", relation="left_of", target="fork", references=("knife",))),
    ("is it true that the cup is behind the plate?",
     Request("holds", relation="behind", target="cup", references=("plate",))),
    ("do you reckon you could put the jar behind the can?", GroundedCommand("jar", "behind", ("can",))),
    ("would you mind moving the cup left of the plate?", GroundedCommand("cup", "left_of", ("plate",))),
    ("could you move it back to where it was?", Request("put_back")),
    ("put the cup back the way it was", Request("put_back")),
    ("bye", Request("goodbye")),
    ("quit", Request("goodbye")),
    ("that's all for today, bye", Request("goodbye")),
    ("ok I'm off, see you", Request("goodbye")),
]


@pytest.mark.parametrize("text,expected", HEARD, ids=[t for t, _ in HEARD])
def test_the_kind_is_heard_over_the_whole_utterance(understander, text, expected):
    assert understander.understand(text, TABLE, context_target="cup") == expected


def test_a_request_with_an_extra_clause_is_still_read_with_its_arguments(understander):
    out = understander.understand("hmm, sorry, where is the spoon?", list(SCENE))
    assert out == Request("where_is", target="spoon")


def test_words_the_classifier_cannot_place_are_not_acted_on(understander):
    out = understander.understand("flibbertigibbet", list(SCENE))
    assert isinstance(out, NluError) and out.error == "not_understood"


def test_the_patterns_read_arguments_after_an_extra_clause():
    grammar = RequestGrammar.load(templates_dir() / "requests.toml")
    said = grammar.arguments("what_means", "brilliant, and what does 'left of' mean?")
    assert said is not None and said.phrase == "left of"


def test_a_claim_is_read_as_the_placement_it_states():
    grammar = RequestGrammar.load(templates_dir() / "requests.toml")
    said = grammar.arguments("holds", "is it the case that the can is near the bowl?")
    assert said is not None and said.statement == "the can near the bowl"


def test_a_model_without_the_classifier_falls_back_to_the_request_patterns(tmp_path: Path):
    """An older model (trained before issue 30) still answers requests: the patterns decide, as before."""
    from nlu.understander import SpacyUnderstander

    u = SpacyUnderstander()
    u.setup()
    u._kinds = None
    assert u.understand("thanks", list(SCENE)) == Request("thanks")


def test_a_cue_phrase_stands_unless_the_request_heard_is_also_worded(understander):
    """"um here you go" is a cue, whatever request its words resemble."""
    assert understander.understand("um here you go", list(SCENE), context_target="cup") == Cue(correction=False)


@pytest.mark.parametrize("text,expected", [
    ("why don't you set the jar behind the can?", GroundedCommand("jar", "behind", ("can",))),
    ("you couldn't move the cup left of the plate, could you?", GroundedCommand("cup", "left_of", ("plate",))),
])
def test_a_commands_question_frame_fills_no_role_and_negates_nothing(understander, text, expected):
    assert understander.understand(text, TABLE) == expected


def test_a_request_names_a_relation_from_the_roles_only_by_a_phrasing_the_ruler_marked(understander):
    """"take back what I showed you" is an undo: its "back" is no "behind"."""
    assert understander.understand("take back what I showed you", list(SCENE)) == Request("undo")
