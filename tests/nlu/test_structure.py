"""How people really talk (issue 30, structure): modifiers, comparatives, negation scope,
self-repairs, preambles with nouns, spoken homophones and cues among fillers. One behaviour per
test, each with a few members of its class; the development lines are tests/data/nlu_dev30_structure.jsonl."""

from __future__ import annotations

from agent.core.outcomes import Cue
from agent.core.outcomes import GroundedCommand as C
from agent.core.paths import ROOT, templates_dir
from nlu.clauses import Clauses
from nlu.cues import CueSpotter
from nlu.heldout import evaluate, read_labelled
from nlu.templates import Templates

SCENE = ["mug", "kettle", "cup", "plate", "bowl", "fork", "knife", "spoon", "tray", "remote", "pepper", "salt"]
DEV = ROOT / "tests" / "data" / "nlu_dev30_structure.jsonl"


def _check(understander, cases, context_target=None):
    for text, expected in cases:
        assert understander.understand(text, SCENE, context_target) == expected, text


def test_manner_and_degree_words_never_become_part_of_an_object(understander):
    _check(understander, [
        ("put the mug squarely behind the kettle", C("mug", "behind", ("kettle",))),
        ("put the cup slightly left of the plate", C("cup", "left_of", ("plate",))),
        ("place the fork neatly to the right of the knife", C("fork", "right_of", ("knife",))),
    ])


def test_a_trailing_phrase_fills_no_role(understander):
    _check(understander, [
        ("put the mug behind the kettle, handle facing me", C("mug", "behind", ("kettle",))),
        ("put the fork next to the knife so that they just touch", C("fork", "close_to", ("knife",))),
        ("put the mug over on the shelf, left of the tray", C("mug", "left_of", ("tray",))),
        ("put the cup right of the bowl on the worktop", C("cup", "right_of", ("bowl",))),
        ("put the cup on top of the tray, handle to the left", C("cup", "on_top_of", ("tray",))),
    ])


def test_the_scene_name_said_with_more_words_is_that_object_unless_the_word_names_another(understander):
    _check(understander, [
        ("place the remote control left of the plate", C("remote", "left_of", ("plate",))),
        ("put the pepper grinder in front of the salt", C("pepper", "in_front_of", ("salt",))),
    ])
    # "towel" is an object noun of its own: the tea towel is not the tea.
    assert understander.understand("put the tea towel left of the cup", ["tea", "cup"]).error == "unknown_object"


def test_a_small_degree_word_with_closer_or_farther_sets_degree_small(understander):
    _check(understander, [
        ("move the cup a smidge closer to the bowl", C("cup", "closer", ("bowl",), "small")),
        ("nudge the fork slightly farther from the knife", C("fork", "farther", ("knife",), "small")),
        ("move the pepper towards the salt a little", C("pepper", "closer", ("salt",), "small")),
        ("could you just slightly nudge the cup nearer the bowl", C("cup", "closer", ("bowl",), "small")),
        ("move the cup closer to the bowl", C("cup", "closer", ("bowl",))),
        ("move the cup much closer to the bowl", C("cup", "closer", ("bowl",))),
    ])


def test_comparatives_of_more_and_less_are_the_dynamic_relations(understander):
    _check(understander, [
        ("move the cup more near the bowl", C("cup", "closer", ("bowl",))),
        ("move the cup less far from the bowl", C("cup", "closer", ("bowl",))),
        ("move the cup more away from the bowl", C("cup", "farther", ("bowl",))),
        ("move the cup less close to the bowl", C("cup", "farther", ("bowl",))),
        ("move the cup a bit more near the bowl", C("cup", "closer", ("bowl",), "small")),
    ])


def test_a_phrasing_that_holds_more_or_less_keeps_its_own_relation(understander):
    _check(understander, [
        ("make less space between the fork and the knife", C("fork", "closer", ("knife",))),
        ("make more room between the fork and the knife", C("fork", "farther", ("knife",))),
    ])


def test_negated_closeness_is_far_from_and_negated_distance_close_to(understander):
    _check(understander, [
        ("put the cup not close to the bowl", C("cup", "far_from", ("bowl",))),
        ("put the cup not next to the bowl", C("cup", "far_from", ("bowl",))),
        ("put the cup not anywhere close to the bowl", C("cup", "far_from", ("bowl",))),
        ("put the cup nowhere near the bowl", C("cup", "far_from", ("bowl",))),
        ("put the cup not far from the bowl", C("cup", "close_to", ("bowl",))),
        ("put the cup not too far from the bowl", C("cup", "close_to", ("bowl",))),
        ("put the cup anywhere but near the bowl", C("cup", "far_from", ("bowl",))),
    ])


def test_a_negated_relation_beside_an_asserted_one_is_dropped_and_others_are_not_guessed(understander):
    assert understander.understand("put the mug behind the kettle, not next to it", SCENE) == \
        C("mug", "behind", ("kettle",))
    assert understander.understand("put the cup not left of the plate", SCENE).kind == "error"


def test_after_a_repair_marker_the_later_relation_object_or_reference_stands(understander):
    _check(understander, [
        ("move the cup left of the plate, sorry, right of it", C("cup", "right_of", ("plate",))),
        ("put the cup on top of the tray er I mean next to the tray", C("cup", "close_to", ("tray",))),
        ("put the fork, no wait, the spoon behind the bowl", C("spoon", "behind", ("bowl",))),
        ("put the cup behind the bowl, sorry, the plate", C("cup", "behind", ("plate",))),
        ("put the mug in front of the kettle. Sorry, behind the kettle.", C("mug", "behind", ("kettle",))),
    ])


def test_repairs_are_rewritten_in_place_and_other_words_after_a_marker_are_kept():
    lex_phrases = [tuple(p.split()) for r in Templates.load().relations.values() for p in r.phrases]
    clauses = Clauses.build(templates_dir() / "clauses.txt", ["left", "right"], lex_phrases)
    assert clauses.repaired("put the cup left of the plate, sorry, right of it") == "put the cup right of the plate"
    assert clauses.repaired("put the can er the jar behind the salt") == "put the jar behind the salt"
    assert clauses.repaired("if it's no trouble, put the jar behind the can") == \
        "if it's no trouble, put the jar behind the can"
    assert clauses.repaired("put the cup behind uh the bowl") == "put the cup behind uh the bowl"


def test_preambles_with_nouns_ground_no_object(understander):
    _check(understander, [
        ("would you be a star and put the cup behind the bowl", C("cup", "behind", ("bowl",))),
        ("do me a favour and put the cup behind the bowl", C("cup", "behind", ("bowl",))),
        ("if you've got a minute, put the cup behind the bowl", C("cup", "behind", ("bowl",))),
        ("be a sweetheart and put the cup behind the bowl", C("cup", "behind", ("bowl",))),
        ("would you mind being a sweetie and putting the cup behind the bowl", C("cup", "behind", ("bowl",))),
    ])


def test_an_unknown_object_in_the_command_itself_is_still_reported(understander):
    for text in ("put the banana left of the cup", "put the cup left of the banana",
                 "put the cup left of the plate and the banana"):
        assert understander.understand(text, SCENE).error == "unknown_object", text


def test_two_and_too_before_a_determiner_or_relation_word_are_to(understander):
    _check(understander, [
        ("put the cup two the left of the plate", C("cup", "left_of", ("plate",))),
        ("move the fork closer two the knife", C("fork", "closer", ("knife",))),
        ("put the cup too the right of the plate", C("cup", "right_of", ("plate",))),
    ])


def test_know_opening_a_cue_is_no_and_you_know_stays_a_filler():
    t = Templates.load()
    spotter = CueSpotter.from_patterns(t.cue_patterns, t.correction_patterns, t.homophones, t.fillers)
    assert spotter.spot("know, put it here") == Cue(correction=True)
    assert spotter.spot("uh know, over here") == Cue(correction=True)
    assert spotter.spot("you know, put it here") == Cue(correction=False)


def test_a_cue_after_an_opening_no_is_a_correction():
    t = Templates.load()
    spotter = CueSpotter.from_patterns(t.cue_patterns, t.correction_patterns, t.homophones, t.fillers)
    for text in ("no, there", "nope, there", "know, there"):
        assert spotter.spot(text) == Cue(correction=True), text


def test_a_cue_among_fillers_is_still_a_cue(understander):
    for text in ("uh, um, here", "um... there", "like, yeah, here, done", "uh... done"):
        assert understander.understand(text, SCENE, "cup") == Cue(correction=False), text
    assert understander.understand("uh um uh", SCENE).error == "empty_input"


def test_the_development_lines_of_every_class_stay_at_95_percent_without_misreads(understander):
    report = evaluate(understander, read_labelled(DEV))
    assert len(report.class_totals) == 7 and min(report.class_totals.values()) >= 30
    assert min(report.class_accuracy(c) for c in report.class_totals) >= 0.95, report.wrong
    assert report.misreads == []


def test_an_object_in_a_trailing_phrase_is_no_further_reference(understander):
    assert understander.understand("put the cup behind the plate with the handle pointing at the bowl", SCENE) == \
        C("cup", "behind", ("plate",))


def test_a_negated_closeness_keeps_away_from_the_place_it_says(understander):
    _check(understander, [
        ("push the fork away from the knife, not close to it", C("fork", "far_from", ("knife",))),
        ("put the fork not beside the knife but far away", C("fork", "far_from", ("knife",))),
    ])


def test_repairs_said_without_the_preposition_or_with_the_whole_task_again(understander):
    _check(understander, [
        ("place the fork behind the knife, um no, make that in front", C("fork", "in_front_of", ("knife",))),
        ("put the cup next to the plate, oh sorry, I meant the fork next to the plate", C("fork", "close_to", ("plate",))),
        ("put the cup behind the bowl know in front of the bowl", C("cup", "in_front_of", ("bowl",))),
        ("put the cup, you know, behind the bowl", C("cup", "behind", ("bowl",))),
    ])


def test_a_relation_word_s_homophone_is_read_before_the_ner(understander):
    assert understander.understand("put the cup on the rite of the plate", SCENE) == C("cup", "right_of", ("plate",))


def test_a_preamble_with_a_relation_word_before_a_complete_command_is_no_object(understander):
    assert understander.understand("on a count of five, put the cup behind the bowl", SCENE) == \
        C("cup", "behind", ("bowl",))
