"""The voice commands end to end: transcribe, say, chat --listen, spoken scripts, and the recording."""

from __future__ import annotations

import re
import wave
from pathlib import Path

import numpy as np
import pytest

from app.cli import main
from agent.core.paths import ROOT
from voice.audio import write_wav

SPEECH = ROOT / "tests" / "data" / "speech"
SCRIPT = Path(__file__).parent / "scripts" / "spoken_teaching.txt"


def test_transcribe_prints_what_was_said(sphinx, capsys) -> None:
    assert main(["transcribe", str(SPEECH / "joe" / "clean" / "c22.wav")]) == 0
    assert capsys.readouterr().out.rstrip().endswith("put the cup between the plate and the bowl")


def test_transcribe_with_parse_prints_the_grounded_command(sphinx, capsys) -> None:
    assert main(["transcribe", str(SPEECH / "joe" / "clean" / "c13.wav"), "--whole", "--parse"]) == 0
    assert '"outcome": {"kind": "command", "target": "cup", "relation": "on_top_of", "references": ["plate"]}' \
        in capsys.readouterr().out


def test_a_file_that_is_not_a_wav_gets_one_sentence(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "reply.wav"
    bad.write_text("hello")
    assert main(["transcribe", str(bad)]) == 1
    err = capsys.readouterr().err
    assert "is not a WAV file" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_say_writes_a_16khz_wav(espeak, tmp_path: Path) -> None:
    out = tmp_path / "reply.wav"
    assert main(["say", "Done.", "--out", str(out)]) == 0
    with wave.open(str(out)) as w:
        assert (w.getframerate(), w.getnchannels(), w.getsampwidth()) == (16000, 1, 2) and w.getnframes() > 0


@pytest.mark.slow
def test_a_spoken_script_reads_back_heard_commands_and_learns_from_a_heard_cue(sphinx) -> None:
    assert main(["run", str(SCRIPT), "--no-record", "-q"]) == 0


def test_a_script_names_a_wav_file_to_be_heard() -> None:
    from agent.core.errors import FormatError
    from app.script import parse_script

    assert parse_script("~ speech/c01.wav\n").steps[0].kind == "hear"
    with pytest.raises(FormatError, match="line 1|:1"):
        parse_script("~ speech/c01.txt\n", "s.txt")


def test_the_recording_holds_heard_and_spoken_audio_with_transcripts(tmp_path: Path) -> None:
    from rerun.chunk import RrdReader

    from recorder.recording import RerunRecorder

    path = tmp_path / "s.rrd"
    with RerunRecorder(path) as rec:
        rec.log_audio("person", "put the cup here", np.zeros(1600, np.int16))
        rec.log_audio("robot", "Done.", np.ones(800, np.int16))
    chunks = {ch.entity_path: ch.to_record_batch() for ch in RrdReader(str(path)).stream()
              if ch.entity_path.startswith("/audio/")}
    assert set(chunks) == {"/audio/person", "/audio/robot"}
    person = chunks["/audio/person"]
    assert person.column("TextLog:text").to_pylist() == [["person: put the cup here"]]
    blob = person.column("AssetAudio:blob").to_pylist()[0][0]
    assert bytes(blob[:4]) == b"RIFF" and len(blob) == 44 + 2 * 1600


@pytest.mark.slow
def test_chat_hears_a_recording_and_asks_back_before_moving(sphinx, tmp_path: Path, capsys, monkeypatch) -> None:
    import io

    from voice.audio import read_wav

    parts = [read_wav(SPEECH / "joe" / "clean" / f"{i}.wav") for i in ("c01", "n01")]
    gap = np.zeros(12000, np.int16)
    write_wav(tmp_path / "talk.wav", np.concatenate([parts[0], gap, parts[1], gap]))
    monkeypatch.setattr("sys.stdin", io.StringIO(""))
    assert main(["chat", "--listen", str(tmp_path / "talk.wav"), "--no-record", "--memory", str(tmp_path / "m.sqlite")]) == 0
    out = capsys.readouterr().out
    assert "you (heard): put the cup to the right of the plate\nrobot: You want the cup to the right of the plate?\n" in out
    assert re.search(r"you \(heard\): (no|nope)\nrobot: All right, I won't do that\.", out)  # both are a no
