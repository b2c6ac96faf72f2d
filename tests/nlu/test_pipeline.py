"""nlu.pipeline: the trained model as spaCy would load it, only faster."""

from __future__ import annotations

import spacy

from nlu import pipeline
from nlu.train import DEFAULT_MODEL_DIR


def _settings(tokenizer) -> tuple[object, ...]:  # type: ignore[no-untyped-def]
    def pattern(f):  # type: ignore[no-untyped-def]
        return None if f is None else f.__self__.pattern

    return (pattern(tokenizer.prefix_search), pattern(tokenizer.suffix_search), pattern(tokenizer.infix_finditer),
            pattern(tokenizer.token_match), pattern(tokenizer.url_match), tokenizer.rules, tokenizer.faster_heuristics)


def test_the_tokenizer_built_bare_has_every_rule_of_the_one_spacy_builds() -> None:
    stock = spacy.load(DEFAULT_MODEL_DIR).tokenizer
    ours = pipeline.load().tokenizer
    assert _settings(ours) == _settings(stock)
    text = "Put the cereal-box 3cm left of the plate, e.g. don't! (it's the U.S. mug) http://x.org :-)"
    assert [t.text for t in ours(text)] == [t.text for t in stock(text)]
