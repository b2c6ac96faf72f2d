"""`spatial-teach view` and `chat --serve` refuse bad input in one sentence, before serving anything."""

from __future__ import annotations

import re
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from app.cli import main


def test_view_refuses_a_missing_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["view", str(tmp_path / "nothing.rrd")]) == 1
    err = capsys.readouterr().err.strip()
    assert err == f"spatial-teach: no recording at {tmp_path / 'nothing.rrd'}"


def test_view_refuses_a_file_that_is_not_a_recording(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    notes = tmp_path / "notes.rrd"
    notes.write_text("hello\n")
    assert main(["view", str(notes)]) == 1
    assert "is not a rerun recording" in capsys.readouterr().err


def test_view_refuses_a_port_that_is_taken(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from tests.dialogue.test_recording import record_a_turn

    rrd = tmp_path / "s.rrd"
    record_a_turn(rrd)
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert main(["view", str(rrd), "--web-port", str(port)]) == 1
    assert f"port {port} on localhost is already in use" in capsys.readouterr().err


def test_view_rejects_a_port_out_of_range(tmp_path: Path) -> None:
    with pytest.raises(SystemExit) as e:
        main(["view", str(tmp_path / "s.rrd"), "--web-port", "70000"])
    assert e.value.code == 2


def test_chat_serve_needs_the_recording(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["chat", "--serve", "--no-record", "--memory", str(tmp_path / "m.sqlite")]) == 1
    assert "cannot be combined with --no-record" in capsys.readouterr().err


def test_stopping_view_stops_rerun_too(tmp_path: Path) -> None:
    from tests.dialogue.test_recording import record_a_turn
    from tests.viewer.test_web_viewer import free_port, page_is_served

    rrd = tmp_path / "s.rrd"
    record_a_turn(rrd)
    web = free_port()
    view = subprocess.Popen([str(Path(sys.executable).parent / "spatial-teach"), "view", str(rrd), "--web-port", str(web),
                             "--grpc-port", str(free_port())], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert view.stdout is not None
    url = re.search(r"http://\S+", view.stdout.readline())
    assert url and page_is_served(url.group(0))
    view.terminate()
    assert view.wait(timeout=60) == 0
    deadline = time.monotonic() + 20
    while page_is_served(url.group(0)) and time.monotonic() < deadline:
        time.sleep(0.5)
    assert not page_is_served(url.group(0))
