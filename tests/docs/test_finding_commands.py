"""How commands are found in markdown (tests/docs/commands.py), and the docs' Chromium flags."""

from __future__ import annotations

import shlex
from pathlib import Path

from tests.docs.commands import Found, find_commands, is_synopsis
from tests.docs.sandbox import ROOT, as_run


def found_in(tmp_path: Path, text: str) -> Found:
    doc = tmp_path / "doc.md"
    doc.write_text(text, encoding="utf-8")
    return find_commands(doc, tmp_path)


def test_each_line_of_a_bash_block_is_a_command_and_hash_lines_after_it_its_output(tmp_path: Path) -> None:
    found = found_in(tmp_path, "text\n\n```bash\nspatial-teach parse \"hi\"\n# {\"kind\": \"request\"}\n"
                               "spatial-teach nlu info   # a comment\n```\n")
    assert [(c.line, c.text, c.output) for c in found.commands] == [
        (4, 'spatial-teach parse "hi"', ('{"kind": "request"}',)), (6, "spatial-teach nlu info   # a comment", ())]
    assert found.commands[0].block == found.commands[1].block


def test_a_line_ending_in_a_backslash_goes_on_in_the_next(tmp_path: Path) -> None:
    found = found_in(tmp_path, "```bash\nprintf 'x\\n' \\\n  | spatial-teach chat --no-record\n```\n")
    assert [c.text for c in found.commands] == ["printf 'x\\n' | spatial-teach chat --no-record"]


def test_an_inline_command_starts_with_a_program_and_may_run_over_a_line_break(tmp_path: Path) -> None:
    found = found_in(tmp_path, "Run `spatial-teach\ndemo` or `.venv/bin/rerun rrd verify x.rrd`; not `--seed 7` nor `rerun`.\n")
    assert [(c.line, c.text, c.inline) for c in found.commands] == [
        (1, "spatial-teach demo", True), (2, ".venv/bin/rerun rrd verify x.rrd", True)]


def test_usage_synopses_are_not_commands() -> None:
    for text in ("spatial-teach run SCRIPT", "spatial-teach demo [--seed N]", "rerun logs/demo-<time>.rrd",
                 "spatial-teach evaluate --learner default|paper", "python -m app …"):
        assert is_synopsis(text), text
    for text in ('.venv/bin/pip install -e ".[test]"', "printf 'a\\n' | spatial-teach chat",
                 "env -u PYTHONDONTWRITEBYTECODE .venv/bin/python x.py", "spatial-teach memory export /tmp/x.jsonl  # JSON Lines"):
        assert not is_synopsis(text), text


def test_a_marker_skips_the_next_block_or_the_rest_of_its_paragraph(tmp_path: Path) -> None:
    found = found_in(tmp_path, "`spatial-teach demo` runs, <!-- not tested: slow --> `spatial-teach evaluate` not.\n\n"
                               "<!-- not tested: a microphone -->\n```bash\nspatial-teach chat --listen mic\n```\n\n"
                               "`spatial-teach nlu info` runs.\n")
    assert [(c.text, c.skip) for c in found.commands] == [
        ("spatial-teach demo", None), ("spatial-teach evaluate", "slow"),
        ("spatial-teach chat --listen mic", "a microphone"), ("spatial-teach nlu info", None)]
    assert not found.unused_markers


def test_a_marker_with_words_skips_only_the_commands_holding_them_and_the_nearer_marker_counts(tmp_path: Path) -> None:
    found = found_in(tmp_path, '<!-- not tested: all -->\n<!-- not tested "train": long -->\n```bash\n'
                               "spatial-teach nlu info\nspatial-teach nlu train\n```\n")
    assert [(c.text, c.skip) for c in found.commands] == [("spatial-teach nlu info", "all"),
                                                           ("spatial-teach nlu train", "long")]


def test_a_marker_that_marks_nothing_is_reported_with_its_line(tmp_path: Path) -> None:
    found = found_in(tmp_path, "intro\n<!-- not tested: stale -->\n\n```bash\nspatial-teach demo\n```\n")
    assert found.unused_markers == ["doc.md:2: the marker 'not tested: stale' marks no command"]
    assert found.commands[0].skip is None


def test_paths_under_tmp_run_inside_the_sandbox(tmp_path: Path) -> None:
    assert as_run("x --memory /tmp/m.sqlite --out logs/tmp/a", tmp_path) == \
        f"x --memory {tmp_path}/tmp/m.sqlite --out logs/tmp/a"


def test_the_chromium_flags_in_the_docs_are_those_the_viewer_test_runs() -> None:
    found = find_commands(ROOT / "docs" / "recording.md", ROOT)
    chromium = [c for c in found.commands if " chromium " in c.text]
    assert chromium, "docs/recording.md gives no Chromium command"
    browser = (ROOT / "tests" / "viewer" / "desktop.py").read_text(encoding="utf-8")
    flags = [w.split("=")[0] for w in shlex.split(chromium[0].text) if w.startswith("--") and w != "--kiosk"]
    flags = [f for f in flags if f != "--window-size"]  # the test sizes the window to its desktop
    assert flags and all(f'"{flag}' in browser for flag in flags), (flags, "tests/viewer/desktop.py")


def test_a_marker_shown_as_code_is_no_marker(tmp_path: Path) -> None:
    found = found_in(tmp_path, "Write `<!-- not tested: REASON -->` before `spatial-teach demo`.\n")
    assert [(c.text, c.skip) for c in found.commands] == [("spatial-teach demo", None)] and not found.unused_markers
