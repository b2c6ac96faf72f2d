"""Word error rate, as benchmarks/bench_speech.py reports it."""

from voice.scoring import wer, word_errors


def test_identical_transcripts_have_no_errors() -> None:
    assert word_errors("Put the cup here.", "put the cup here") == (0, 4)


def test_a_substitution_a_deletion_and_an_insertion_count_one_each() -> None:
    assert word_errors("put the cup on the plate", "put a cup the plate now") == (3, 6)


def test_the_corpus_rate_weighs_utterances_by_their_words() -> None:
    assert wer([("a b c d", "a b c d"), ("yes", "no")]) == 1 / 5
