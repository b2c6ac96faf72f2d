"""The domain language model: a proper back-off trigram model, built from templates/ and shipped fresh."""

from __future__ import annotations

import math
import shutil
from dataclasses import replace
from pathlib import Path

import pytest

import voice.corpus
from agent.core.paths import templates_dir
from voice.corpus import answers, corpus_hash, normalise, sentences
from voice.language_model import BackoffModel, arpa
from voice.sphinx import DICT_FILE, LM_FILE, MODEL_DIR, RECORD_FILE, build, dictionary, is_stale, read_record


def parse(text: str) -> tuple[list[dict[tuple[str, ...], float]], list[dict[tuple[str, ...], float]]]:
    probs: list[dict[tuple[str, ...], float]] = [{}, {}, {}]
    bows: list[dict[tuple[str, ...], float]] = [{}, {}, {}]
    order = 0
    for line in text.splitlines():
        if line.endswith("-grams:"):
            order = int(line[1])
        elif order and line and not line.startswith("\\"):
            cols = line.split("\t")
            gram = tuple(cols[1].split())
            probs[order - 1][gram] = 10 ** float(cols[0])
            if len(cols) > 2:
                bows[order - 1][gram] = 10 ** float(cols[2])
    return probs, bows


def p(probs, bows, gram: tuple[str, ...]) -> float:
    if gram in probs[len(gram) - 1]:
        return probs[len(gram) - 1][gram]
    return bows[len(gram) - 2].get(gram[:-1], 1.0) * p(probs, bows, gram[1:])


CORPUS = [s.split() for s in ["put the cup here", "put the cup there", "move the bowl here", "yes", "no"]]


@pytest.mark.parametrize("history", [("<s>", "put"), ("put", "the"), ("the", "bowl"), ("<s>",), ("cup",), ("move", "the")])
def test_every_history_s_next_word_probabilities_sum_to_one(history: tuple[str, ...]) -> None:
    probs, bows = parse(arpa(CORPUS))
    vocab = [w for (w,) in probs[0] if w != "<s>"]
    assert math.fsum(p(probs, bows, (*history, w)) for w in vocab) == pytest.approx(1.0, abs=1e-3)


def test_a_seen_continuation_is_likelier_than_an_unseen_one() -> None:
    probs, bows = parse(arpa(CORPUS))
    assert p(probs, bows, ("the", "cup", "here")) > p(probs, bows, ("the", "cup", "yes"))


@pytest.mark.parametrize("sentence", ["put the cup here", "move the cup there", "yes", "put the bowl"])
def test_a_sentence_read_back_from_the_arpa_text_scores_as_its_back_off_arithmetic_says(sentence: str) -> None:
    text = arpa(CORPUS)
    probs, bows = parse(text)
    toks = ["<s>", *sentence.split(), "</s>"]
    expected = sum(math.log10(p(probs, bows, tuple(toks[max(0, i - 2):i + 1]))) for i in range(1, len(toks)))
    assert BackoffModel(text).log10(sentence.split()) == pytest.approx(expected, abs=1e-3)


def test_a_word_the_model_does_not_know_costs_as_much_as_its_least_likely_word() -> None:
    model = BackoffModel(arpa(CORPUS))
    least = min(model.word_log10((), w) for w in ("put", "the", "cup", "here", "there", "move", "bowl", "yes", "no"))
    assert model.word_log10((), "spin") == least
    assert model.log10("put the cup here".split()) > model.log10("put the spin here".split())


def test_the_shipped_model_was_built_from_these_templates() -> None:
    """If this fails, rebuild it: python -m voice.build"""
    record = read_record(MODEL_DIR)
    assert record is not None and record["corpus_sha256"] == corpus_hash()
    assert not is_stale()


def test_a_rebuild_writes_the_shipped_model_byte_for_byte(tmp_path: Path) -> None:
    """The record's hash covers the templates; this covers the rest the build reads (voice/corpus.py and
    voice/language_model.py's code, the wheel's pronouncing dictionary). If it fails: python -m voice.build"""
    pytest.importorskip("pocketsphinx", reason='pocketsphinx is not installed (pip install -e ".[speech]")')
    build(tmp_path)
    for name in (LM_FILE, DICT_FILE, RECORD_FILE):
        assert (tmp_path / name).read_bytes() == (MODEL_DIR / name).read_bytes(), f"{name} is stale: python -m voice.build"


def test_a_changed_phrasing_makes_the_shipped_model_stale(tmp_path: Path) -> None:
    copy = tmp_path / "templates"
    shutil.copytree(templates_dir(), copy)
    assert not is_stale(MODEL_DIR, copy)
    with open(copy / "commands" / "right_of.txt", "a", encoding="utf-8") as fh:
        fh.write("rightish of\n")
    assert is_stale(MODEL_DIR, copy)


def test_a_relation_s_number_of_references_makes_the_shipped_model_stale(monkeypatch: pytest.MonkeyPatch) -> None:
    """relations.toml's `references` decide how many objects a sampled command names: part of the corpus."""
    more = tuple(replace(s, max_references=3) if s.id == "between" else s for s in voice.corpus.DEFAULT_RELATIONS)
    monkeypatch.setattr(voice.corpus, "DEFAULT_RELATIONS", more)
    assert is_stale()


def test_the_dictionary_gives_every_pronunciation_of_a_word_the_usual_one_first() -> None:
    text = dictionary(["to", "cup"], {"to": ["T UW", "T IH", "T AH"], "cup": ["K AH P"]})
    assert text.splitlines() == ["to T UW", "to(2) T IH", "to(3) T AH", "cup K AH P"]


def test_the_shipped_dictionary_has_the_variants_of_the_domain_s_words() -> None:
    lines = (MODEL_DIR / DICT_FILE).read_text(encoding="utf-8").splitlines()
    assert {"the DH AH", "the(2) DH IY", "between B IH T W IY N", "between(2) B IY T W IY N"} <= set(lines)


def test_the_corpus_says_every_relation_and_the_answers() -> None:
    text = " | ".join(sentences(2000))
    for phrase in ("to the right of", "in front of", "on top of", "between", "among", "closer to", "farther from",
                   "on the other side of", "far from", "close to", "behind", "left of"):
        assert phrase in text
    a = answers()
    assert "yes" in a.yes and "no" in a.no and not set(a.yes) & set(a.no)


def test_tagged_lines_of_the_command_files_are_no_phrasings() -> None:
    """"gap_words: increase widen ..." and "moving_verbs: ..." are settings, not things people say."""
    words = {w for s in sentences(2000) for w in s.split()}
    assert not {"gap_words", "gap_nouns", "more_references", "moving_verbs", "keywords"} & words


def test_the_corpus_is_the_same_for_the_same_seed() -> None:
    assert sentences(300, seed=3) == sentences(300, seed=3) != sentences(300, seed=4)


def test_transcripts_are_compared_in_lower_case_words() -> None:
    assert normalise("No, put it HERE!") == "no put it here"
