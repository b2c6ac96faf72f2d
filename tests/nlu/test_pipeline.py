"""The spaCy pipeline as loaded: the bare tokenizer, the relation ruler and the direct token-vector pass."""

from __future__ import annotations

import numpy
import pytest
import spacy

from nlu import pipeline
from nlu.train import DEFAULT_MODEL_DIR
from nlu.understander import SpacyUnderstander

from .conftest import SCENE


@pytest.fixture(scope="module")
def nlp(understander):
    return understander._nlp  # with the ruler's phrases


def test_the_direct_tok2vec_pass_is_installed(nlp):
    assert "predict" in vars(nlp.get_pipe("tok2vec"))


@pytest.mark.parametrize("text", ["put the cup to the right of the plate", "Between the fork and the spoon, put it",
                                  "uh so yeah", "x", "PUT THE DAXLOKFEN LEFT OF THE CERAL BOX!!", "a " * 60])
def test_the_direct_tok2vec_pass_gives_thincs_vectors_bit_for_bit(nlp, text):
    doc = nlp.make_doc(text)
    direct = pipeline._DirectTok2Vec(nlp.get_pipe("tok2vec").model)(doc)
    assert numpy.array_equal(direct, nlp.get_pipe("tok2vec").model.predict([doc])[0])


def test_another_architecture_keeps_thincs_forward_pass(nlp):
    with pytest.raises(ValueError):
        pipeline._DirectTok2Vec(nlp.get_pipe("ner").model)


def test_an_empty_text_still_goes_through_thinc(nlp):
    assert len(nlp("")) == 0 and nlp("").tensor.shape[0] == 0


def test_a_clause_is_read_by_the_pipeline_once():
    u = SpacyUnderstander()
    u.setup()
    read: list[str] = []
    inner = u._nlp

    def counting(text):
        read.append(text)
        return inner(text)

    u._nlp = counting
    u.understand("Slide the spoon to the left. Place it in front of the cup.", list(SCENE))
    assert sorted(read) == sorted(set(read)) and len(read) == 2



def _settings(tokenizer) -> tuple[object, ...]:
    def pattern(f):
        return None if f is None else f.__self__.pattern

    return (pattern(tokenizer.prefix_search), pattern(tokenizer.suffix_search), pattern(tokenizer.infix_finditer),
            pattern(tokenizer.token_match), pattern(tokenizer.url_match), tokenizer.rules, tokenizer.faster_heuristics)


def test_the_tokenizer_built_bare_has_every_rule_of_the_one_spacy_builds() -> None:
    stock = spacy.load(DEFAULT_MODEL_DIR).tokenizer
    ours = pipeline.load().tokenizer
    assert _settings(ours) == _settings(stock)
    text = "Put the cereal-box 3cm left of the plate, e.g. don't! (it's the U.S. mug) http://x.org :-)"
    assert [t.text for t in ours(text)] == [t.text for t in stock(text)]
