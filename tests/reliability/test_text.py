"""Class 1 and 9: text that is not clean UTF-8, and hostile sizes, get an answer; the batch goes on."""

from __future__ import annotations

import json
import time

import pytest
from hypothesis import given
from hypothesis import strategies as st

from nlu.understander import MAX_OBJECTS, MAX_UTTERANCE_CHARS, SpacyUnderstander, screened
from tests.reliability.conftest import BOUNDED, assert_one_readable_line, spatial_teach

OBJECTS = ["cup", "plate", "milk"]
# Any code point, lone surrogates included (what "\ud800" in JSON or surrogateescape'd argv gives).
ANY_TEXT = st.text(alphabet=st.characters(min_codepoint=0, max_codepoint=0x10FFFF), max_size=80)


@pytest.fixture(scope="module")
def understander() -> SpacyUnderstander:
    u = SpacyUnderstander()
    u.setup()
    return u


@BOUNDED
@given(text=ANY_TEXT)
def test_any_code_points_give_an_outcome_never_an_exception(understander, text):
    outcome = understander.understand(text, OBJECTS)
    assert outcome.kind in ("command", "cue", "error", "request")


@BOUNDED
@given(names=st.lists(ANY_TEXT.filter(str.strip), max_size=5), text=ANY_TEXT)
def test_hostile_object_names_give_an_outcome(understander, names, text):
    assert understander.understand(text, names).kind in ("command", "cue", "error", "request")


def test_lone_surrogates_become_replacement_characters():
    text, names = screened("put the cup\ud800 left of the plate", ["cup\udcff"])
    assert text == "put the cup\ufffd left of the plate" and names == ["cup\ufffd"]


def test_a_line_past_the_limit_is_refused_quickly_with_a_sentence(understander):
    start = time.perf_counter()
    outcome = understander.understand("😀" * 2000, OBJECTS)
    assert time.perf_counter() - start < 0.5
    assert outcome.error == "too_long" and str(MAX_UTTERANCE_CHARS) in outcome.message


def test_too_many_objects_are_refused_with_a_sentence(understander):
    outcome = understander.understand("put the cup left of the plate", [f"thing {i}" for i in range(20_000)])
    assert outcome.error == "too_many_objects" and str(MAX_OBJECTS) in outcome.message


def test_parse_jsonl_answers_every_line_in_order_whatever_it_holds(tmp_path):
    good = {"id": "ok", "text": "put the cup left of the plate", "objects": OBJECTS}
    lines = [
        json.dumps(good).encode(),
        b'{"id": "sur", "text": "put the cup \\ud800 left of the plate", "objects": ["cup", "plate"]}',
        b'{"id": "bytes", "text": "put the \xff\xfe cup", "objects": ["cup"]}',
        b"not json at all",
        b"[" * 5000 + b"]" * 5000,
        b'{"id": "big", "text": "x", "objects": [], "n": ' + b"9" * 5000 + b"}",
        b'{"id": "inf", "text": "x", "objects": [1e999]}',
        json.dumps({"id": "type", "text": 3, "objects": OBJECTS}).encode(),
        json.dumps(dict(good, id="last")).encode(),
    ]
    src = tmp_path / "batch.jsonl"
    src.write_bytes(b"\n".join(lines) + b"\n")
    run = spatial_teach(tmp_path, "parse", "--jsonl", str(src))
    out = [json.loads(ln) for ln in run.stdout.decode().splitlines()]
    assert len(out) == len(lines)
    assert [o["id"] for o in out] == ["ok", "sur", "bytes", None, None, "big", "inf", "type", "last"]
    assert out[0]["kind"] == "command" and out[-1]["kind"] == "command"
    assert all("line " in o["message"] or ":" in o["message"] for o in out[2:-1])
    assert run.returncode == 2
    assert_one_readable_line(run.stderr)


def test_parse_jsonl_from_stdin_answers_invalid_bytes_and_goes_on(tmp_path):
    good = json.dumps({"id": "a", "text": "put the cup left of the plate", "objects": OBJECTS}).encode()
    run = spatial_teach(tmp_path, "parse", "--jsonl", "-", input=b"\xc3\x28\xa0\n" + good + b"\n")
    out = [json.loads(ln) for ln in run.stdout.decode().splitlines()]
    assert [o["kind"] for o in out] == ["error", "command"] and "UTF-8" in out[0]["message"]


def test_parse_text_with_invalid_bytes_answers(tmp_path):
    import subprocess
    import sys

    from tests.reliability.conftest import cli_env

    run = subprocess.run([sys.executable.encode(), b"-m", b"app", b"parse", b"put the \xff cup left of the plate",
                          b"--objects", b"cup,plate"], capture_output=True, cwd=tmp_path, env=cli_env(tmp_path),
                         timeout=120)
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout)["kind"] in ("command", "error")
