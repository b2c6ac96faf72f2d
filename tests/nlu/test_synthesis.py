from __future__ import annotations

import json
import re

import numpy as np
import pytest
import spacy

from agent.core.paths import ROOT
from nlu.synthesis import LABELS, REFERENCE, RELATION, TARGET, pluralise, synthesise, typo
from nlu.templates import Templates


def _sentences(n: int, seed: int = 0):
    return synthesise(Templates.load(), n, np.random.default_rng(seed))


def test_the_same_seed_gives_the_same_sentences():
    assert _sentences(200, 3) == _sentences(200, 3)


def test_another_seed_gives_other_sentences():
    assert _sentences(50, 3) != _sentences(50, 4)


def test_every_span_lies_on_token_boundaries():
    nlp = spacy.blank("en")
    for a in _sentences(500):
        doc = nlp.make_doc(a.text)
        for s, e, label in a.spans:
            assert label in LABELS
            assert doc.char_span(s, e) is not None, (a.text, a.text[s:e])


def test_spans_never_overlap_and_never_include_surrounding_spaces():
    for a in _sentences(500):
        spans = sorted(a.spans)
        for (_, e1, _), (s2, _, _) in zip(spans, spans[1:]):
            assert e1 <= s2, a.text
        for s, e, _ in spans:
            assert a.text[s:e] == a.text[s:e].strip() and e > s


def test_complete_commands_have_one_target_a_relation_and_references():
    complete = [a for a in _sentences(400) if {lab for *_, lab in a.spans} == set(LABELS)]
    assert len(complete) > 300
    for a in complete:
        labels = [lab for *_, lab in a.spans]
        assert labels.count(TARGET) == 1 and labels.count(RELATION) >= 1 and labels.count(REFERENCE) >= 1
    # A second relation phrase (negated, or a side word) is the exception, not the rule.
    assert sum([lab for *_, lab in a.spans].count(RELATION) == 1 for a in complete) > 0.75 * len(complete)


def test_reference_count_follows_the_relation():
    from nlu.synthesis import Synthesiser

    t = Templates.load()
    s = Synthesiser(t, np.random.default_rng(0))
    between, among = set(t.relations["between"].phrases), set(t.relations["among"].phrases)
    for _ in range(1500):
        a = s.command()
        relations = [a.text[s_:e].lower() for s_, e, lab in a.spans if lab == RELATION]
        if len(relations) != 1:
            continue  # a negated phrase or a side word: their references are counted with them
        rel = relations[0]
        n_refs = sum(lab == REFERENCE for *_, lab in a.spans)
        if rel in between:
            assert n_refs == 2, a.text
        elif rel in among:
            assert 2 <= n_refs <= 4, a.text
        elif rel in {p for r in t.relations.values() for p in r.phrases}:
            assert n_refs == 1, a.text


@pytest.mark.parametrize("name", ["nlu_heldout.jsonl", "nlu_heldout_fresh.jsonl"])
def test_heldout_sentences_are_not_in_the_training_sentences(name):
    def key(text: str) -> str:
        return " ".join(re.findall(r"[a-z0-9']+", text.lower()))

    training = {key(a.text) for a in synthesise(Templates.load(), 4000, np.random.default_rng([0, 1]))}
    with open(ROOT / "tests" / "data" / name, encoding="utf-8") as fh:
        heldout = [json.loads(line)["text"] for line in fh if line.strip()]
    leaked = [t for t in heldout if key(t) and key(t) in training]
    assert not leaked


def test_pluralise_follows_english_rules():
    assert [pluralise(w) for w in ("cup", "box", "knife", "shelf", "dish", "berry", "toy")] == \
        ["cups", "boxes", "knives", "shelves", "dishes", "berries", "toys"]


def test_a_typo_changes_a_long_word_by_one_edit_and_leaves_short_words():
    from nlu.names import edit_distance

    rng = np.random.default_rng(0)
    for _ in range(100):
        assert edit_distance(typo("plate", rng), "plate") <= 1
    assert typo("cup", rng) == "cup"
