"""The chat, run and diagram commands as a user calls them."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from app.cli import main
from app.commands._options import viewer_command
from app.commands.diagram import embed
from agent.dialogue.manager import mermaid
from agent.core.paths import ROOT
from tests.dialogue.conftest import SCRIPTS

TRANSCRIPTS = Path(__file__).parent / "transcripts"


def chat(transcript: Path, memory: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "app", "chat", "--scene", str(SCRIPTS / "scene.json"), "--memory", str(memory),
         "--no-record"], input=transcript.read_text(), capture_output=True, text=True, timeout=120)


def test_a_piped_chat_prints_the_golden_transcript(tmp_path: Path) -> None:
    """Regenerate after review: python -m app chat --scene tests/dialogue/scripts/scene.json --memory /tmp/x.sqlite
    --no-record < tests/dialogue/transcripts/teach_and_perform.in > tests/dialogue/transcripts/teach_and_perform.out"""
    done = chat(TRANSCRIPTS / "teach_and_perform.in", tmp_path / "memory.sqlite")
    assert done.returncode == 0, done.stderr
    assert done.stdout == (TRANSCRIPTS / "teach_and_perform.out").read_text()


UNSURE = SCRIPTS / "44_like_this_yes.txt"
"""Its first lines leave the robot unsure of 'right of' (the bowl stands where it would put the cup)."""


def unsure_lines() -> str:
    """Script 44's person up to the command the robot is unsure of, as chat input."""
    lines = [ln for ln in UNSURE.read_text().splitlines() if ln.startswith((">", "/"))]
    upto = lines.index("/move bowl 0.25 0.05") + 2
    return "\n".join(ln.lstrip("> ") if ln.startswith(">") else ln for ln in lines[:upto]) + "\n"


@pytest.mark.parametrize("flag, asks", [([], True), (["--confirmations", "off"], False)])
def test_chat_asks_like_this_where_unsure_unless_confirmations_are_off(tmp_path: Path, flag: list[str], asks: bool) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "app", "chat", "--scene", str(SCRIPTS / "scene.json"), "--memory", str(tmp_path / "m.sqlite"),
         "--no-record", *flag], input=unsure_lines(), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    last = done.stdout.strip().splitlines()[-1]
    assert ("Like this? Say yes or no." in last) is asks
    assert ("Can you show me?" in last) is not asks


def test_run_follows_the_scripts_confirmations_unless_told_otherwise(capsys) -> None:
    assert main(["run", str(UNSURE), "--no-record", "--quiet"]) == 0
    assert main(["run", str(UNSURE), "--no-record", "--quiet", "--confirmations", "off"]) == 1
    assert "Can you show me?" in capsys.readouterr().err


def test_a_failing_expectation_exits_non_zero_with_a_diff(tmp_path: Path, capsys) -> None:
    script = tmp_path / "wrong.txt"
    script.write_text(f"@scene {SCRIPTS / 'scene.json'}\n> put the cup to the right of the plate\n? reply ~ ^Done\n")
    assert main(["run", str(script), "--no-record", "--quiet"]) == 1
    err = capsys.readouterr().err
    assert f"{script}:3: expectation failed: ? reply ~ ^Done" in err
    assert "- robot: (a reply matching /^Done/)" in err
    assert "+ robot: I am sorry, I don't know what 'to the right of' means yet" in err


def test_a_malformed_script_is_rejected_with_its_line(tmp_path: Path, capsys) -> None:
    script = tmp_path / "bad.txt"
    script.write_text("> hello\n? weather sunny\n")
    assert main(["run", str(script)]) == 2
    assert f"{script}:2" in capsys.readouterr().err


def test_the_diagram_in_the_docs_is_up_to_date() -> None:
    """Regenerate with: spatial-teach diagram"""
    text = mermaid().rstrip("\n") + "\n"
    assert (ROOT / "docs" / "dialogue.mmd").read_text() == text
    md = (ROOT / "docs" / "dialogue.md").read_text()
    assert embed(md, text) == md


def test_the_diagram_command_writes_the_machine_and_refreshes_the_doc(tmp_path: Path) -> None:
    out, doc = tmp_path / "d.mmd", tmp_path / "d.md"
    doc.write_text("# Title\n<!-- diagram:begin -->\nold\n<!-- diagram:end -->\nafter\n")
    assert main(["diagram", "--out", str(out), "--doc", str(doc)]) == 0
    assert "wait_for_cue --> understand: hear" in out.read_text()
    md = doc.read_text()
    assert "old" not in md and "```mermaid\n" + out.read_text() + "```" in md and md.endswith("after\n")


def test_the_demo_teaches_and_performs_and_leaves_a_recording(tmp_path: Path) -> None:
    rrd = tmp_path / "demo.rrd"
    headless = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    done = subprocess.run([sys.executable, "-m", "app", "demo", "--record", str(rrd), "--memory",
                           str(tmp_path / "m.sqlite")], capture_output=True, text=True, timeout=120, env=headless)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert "robot: I am sorry, I don't know what 'to the right of' means yet, can you show me what to do?" in lines
    assert "robot: Thanks, I think I now know the meaning of 'between' a bit better." in lines
    assert lines.count("robot: Done.") == 2  # "right of" and "between", each in a new arrangement
    *dialogue, opener = lines
    assert all(line.startswith(("person: ", "robot: ", "(", "The session is recorded")) for line in dialogue)
    program, command, path = opener.split(" ")  # no display: the web viewer, which needs none
    assert Path(program).name == "spatial-teach" and command == "view" and path == str(rrd) and rrd.stat().st_size > 0


@pytest.mark.parametrize("env, expected", [({}, "spatial-teach view"), ({"DISPLAY": ":0"}, "rerun"),
                                           ({"WAYLAND_DISPLAY": "wayland-0"}, "rerun")])
def test_the_demo_suggests_the_viewer_that_can_open_here(env: dict[str, str], expected: str,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    monkeypatch.setenv("PATH", "")  # the programs are then named by their path beside the interpreter
    *program, path = viewer_command("logs/demo.rrd").split(" ")
    assert " ".join([Path(program[0]).name, *program[1:]]) == expected and path == "logs/demo.rrd"


def test_a_headless_chat_names_the_web_viewer_for_its_recording(tmp_path: Path) -> None:
    rrd = tmp_path / "chat.rrd"
    headless = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    done = subprocess.run([sys.executable, "-m", "app", "chat", "--record", str(rrd), "--memory", str(tmp_path / "m.sqlite")],
                          input="/quit\n", capture_output=True, text=True, timeout=120, env=headless)
    assert done.returncode == 0, done.stderr
    hint = next(line for line in done.stderr.splitlines() if line.startswith(f"Recording to {rrd}."))
    *_, program, command, path = hint.split(" ")
    assert Path(program).name == "spatial-teach" and command == "view" and path == str(rrd)


@pytest.mark.parametrize("command, option", [
    (["chat", "--seed", "-1"], "--seed"), (["demo", "--seed", "-1"], "--seed"),
    (["run", "x.txt", "--seed", "-5"], "--seed"), (["demo", "--candidates", "0"], "--candidates"),
])
def test_a_negative_seed_or_no_candidates_is_a_usage_error_not_a_traceback(command, option, capsys) -> None:
    with pytest.raises(SystemExit) as e:
        main(command)
    assert e.value.code == 2
    assert f"argument {option}: must be at least" in capsys.readouterr().err


def test_ctrl_c_ends_chat_cleanly_with_the_memory_intact(tmp_path: Path) -> None:
    import signal

    from agent.memory.long_term import LongTermMemory

    memory = tmp_path / "memory.sqlite"
    proc = subprocess.Popen([sys.executable, "-m", "app", "chat", "--scene", str(SCRIPTS / "scene.json"),
                             "--memory", str(memory), "--no-record"],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdin is not None and proc.stdout is not None
    proc.stdin.write("put the cup to the right of the plate\n/move cup 0.25 0.0\nput it here\n")
    proc.stdin.flush()
    for line in proc.stdout:
        if line.startswith("robot: Thanks"):
            break
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert "Traceback" not in err
    with LongTermMemory(memory) as m:
        assert len(m) == 1


@pytest.mark.parametrize("given, transfer", [([], True), (["--transfer", "off"], False), (["--transfer", "on"], True)])
def test_chat_borrows_models_between_relations_unless_told_not_to(given, transfer) -> None:
    from app.cli import build_parser
    from app.commands._options import session_options

    args = build_parser().parse_args(["chat", "--no-record", *given])
    assert session_options(args).transfer is transfer


def test_run_and_the_library_do_not_borrow_unless_the_script_says_so() -> None:
    from app.script import parse_script
    from app.session import SessionOptions

    assert SessionOptions().transfer is False
    assert parse_script("> hello").transfer is False
    assert parse_script("@transfer on\n> hello").transfer is True

