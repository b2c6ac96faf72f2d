"""Every robot sentence comes from templates/responses.toml, and every key the code uses exists."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from agent.core.paths import ROOT
from agent.dialogue.replies import fields_of, objects_phrase, plural, render, responses

CODE = sorted((ROOT / "agent" / "dialogue").glob("*.py"))


def keys_used_in_code() -> set[str]:
    keys: set[str] = set()
    for path in CODE:
        if not path.exists():
            continue
        src = path.read_text()
        keys |= set(re.findall(r"""(?:render|_say)\(\s*["']([a-z_]+)["']""", src))
        keys |= {f"{prefix}{name}" for prefix, names in [("direction_", ("right", "behind", "left", "front", "right_behind",
                 "left_behind", "left_front", "right_front", "any", "toward", "away", "sideways"))] for name in names}
        keys |= {f"failure_{r}" for r in ("unreachable", "dropped", "off_target", "unknown_object", "other")}
    return keys


@pytest.mark.parametrize("key", sorted(responses()))
def test_every_template_renders_with_its_fields(key: str) -> None:
    template = responses()[key]
    text = render(key, **{f: 0.5 for f in fields_of(template)})
    assert text and "{" not in text


def test_every_key_the_code_says_exists() -> None:
    missing = keys_used_in_code() - set(responses())
    assert not missing


def test_a_missing_field_is_a_bug() -> None:
    with pytest.raises(KeyError):
        render("no_model")


def test_an_unknown_key_is_a_bug() -> None:
    with pytest.raises(KeyError):
        render("no_such_reply")


def test_the_papers_sentences_are_kept_word_for_word() -> None:
    assert render("no_model", phrase="to the right of") == "I am sorry, I don't know what 'to the right of' means yet, can you show me what to do?"
    assert render("insufficient_model", why="every place I considered collides with the cereal box") == (
        "Sorry, I cannot do it with my current knowledge: every place I considered collides with the cereal box. "
        "Can you show me what I should do?")
    assert render("thanks", phrase="to the right of") == "Thanks, I think I now know the meaning of 'to the right of' a bit better."


def test_references_are_joined_in_plain_english() -> None:
    assert objects_phrase(["plate"]) == "the plate"
    assert objects_phrase(["fork", "spoon"]) == "the fork and the spoon"
    assert objects_phrase(["a", "b", "c"]) == "the a, the b and the c"


def test_plural_follows_the_count() -> None:
    assert plural(1, "demonstration") == "demonstration"
    assert plural(2, "demonstration") == "demonstrations"
    assert plural(0, "relation") == "relations"


def test_no_reply_sentence_is_written_in_the_dialogue_code() -> None:
    src = Path(ROOT / "agent" / "dialogue" / "manager.py").read_text()
    # A reply would be a string literal with a space and a capital letter or sentence punctuation,
    # passed to the speaker; docstrings and log messages do not go through _say_text.
    assert not re.search(r"_say_text\(\s*f?[\"']", src)
