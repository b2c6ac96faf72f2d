"""`chat --listen mic` with a real sound device: a PulseAudio daemon of the test's own (sound_server.py).

The chat runs as a person runs it, a subprocess reading the default input device through
sounddevice, PortAudio and ALSA's pulse plugin; the room plays the spoken test set's recordings
into it. Without the Debian packages (pulseaudio, libportaudio2) these tests skip; .ci/run
installs them.
"""

from __future__ import annotations

import os
import pty
import re
import signal
import subprocess
import threading
import time
from pathlib import Path
from typing import Iterator

import numpy as np
import pytest
from scipy.signal import resample_poly

from agent.core.paths import ROOT
from tests.viewer.chat import EXE, checkout_env
from tests.voice.conftest import need
from tests.voice.sound_server import SoundServer, client_env, missing, own_capture_devices
from voice.audio import read_wav
from voice.microphone import StreamResampler

SPEECH = ROOT / "tests" / "data" / "speech" / "joe" / "clean"
READY = "Listening to the microphone"
START = 300.0
"""Seconds a chat may take to start on a loaded machine (it is about 2-10 s)."""


def said(name: str) -> np.ndarray:
    """A recording of the spoken test set (utterances.tsv), with half a second of room before and after."""
    gap = np.zeros(8000, np.int16)
    return np.concatenate([gap, read_wav(SPEECH / f"{name}.wav"), gap])


@pytest.fixture
def sound_server(tmp_path: Path) -> Iterator[SoundServer]:
    need("pocketsphinx", "speech")
    reason = missing()
    if reason:
        pytest.skip(reason)
    with SoundServer(tmp_path / "pulse") as server:
        yield server


class ListeningChat:
    """`spatial-teach chat --listen mic...` as a subprocess: lines typed in, stdout and stderr lines out."""

    def __init__(self, args: list[str], env: dict[str, str], tmp_path: Path, *, stdin: int | None = None) -> None:
        self.process = subprocess.Popen(
            [str(EXE), "chat", *args, "--no-record", "--memory", str(tmp_path / "memory.sqlite")],
            stdin=subprocess.PIPE if stdin is None else stdin, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
            text=True, env=checkout_env({**os.environ, **env}), bufsize=1)
        self.out: list[str] = []
        self.err: list[str] = []
        for name, stream in (("out", self.process.stdout), ("err", self.process.stderr)):
            threading.Thread(target=self._pump, args=(name, stream), daemon=True).start()

    def _pump(self, name: str, stream) -> None:
        for line in stream:
            (self.out if name == "out" else self.err).append(line.rstrip("\n"))

    def wait_for(self, pattern: str, *, on: str = "out", timeout: float = 120.0) -> str:
        """The first line on stdout (or stderr) that matches `pattern`; fails with what was seen."""
        deadline = time.monotonic() + timeout
        ended = False
        while time.monotonic() < deadline:
            for line in self.out if on == "out" else self.err:
                if re.search(pattern, line):
                    return line
            if ended:
                break
            ended = self.process.poll() is not None  # one more look once it has ended: its last lines
            time.sleep(0.2)
        raise AssertionError(f"no line matching {pattern!r} on std{on}; stdout: {self.out[-8:]}; stderr: {self.err[-5:]}")

    def type(self, line: str) -> None:
        assert self.process.stdin is not None
        self.process.stdin.write(line + "\n")
        self.process.stdin.flush()

    def end(self, timeout: float = 60.0) -> tuple[int, float]:
        """Wait for the chat to end by itself: its exit code and how long it took."""
        t0 = time.monotonic()
        try:
            code = self.process.wait(timeout=timeout)
        finally:
            if self.process.poll() is None:
                self.process.kill()
                self.process.wait()
        time.sleep(0.2)  # the last lines reach the pumps
        return code, time.monotonic() - t0


@pytest.mark.slow
def test_chat_hears_a_spoken_command_through_the_microphone_reads_it_back_and_acts_on_a_spoken_yes(
        sound_server: SoundServer, tmp_path: Path) -> None:
    chat = ListeningChat(["--listen", "mic"], sound_server.env, tmp_path)
    assert chat.wait_for(READY, on="err", timeout=START) == \
        "Listening to the microphone 'default' (16000 Hz): speak, or type; /quit or Ctrl-C ends."
    sound_server.play(said("c01"))
    chat.wait_for(r"^robot: You want the cup to the right of the plate\?$")
    sound_server.play(said("y01"))
    chat.wait_for(r"^robot: I am sorry, I don't know what 'to the right of' means yet")
    chat.type("/quit")
    code, seconds = chat.end()
    assert chat.out == [
        "you (heard): put the cup to the right of the plate",
        "robot: You want the cup to the right of the plate?",
        "you (heard): yes",
        "robot: I am sorry, I don't know what 'to the right of' means yet, can you show me what to do?",
    ]
    assert code == 0 and seconds < 10 and chat.err == [chat.err[0]]


@pytest.mark.slow
def test_a_listening_chat_goes_on_after_piped_input_ends_and_ctrl_c_ends_it_at_once(
        sound_server: SoundServer, tmp_path: Path) -> None:
    chat = ListeningChat(["--listen", "mic"], sound_server.env, tmp_path)
    chat.wait_for(READY, on="err", timeout=START)
    assert chat.process.stdin is not None
    chat.process.stdin.close()  # the typed input ends; the microphone does not
    sound_server.play(said("m01"))
    heard = chat.wait_for(r"^you \(heard\): ")
    chat.wait_for(r"^robot: ")
    chat.process.send_signal(signal.SIGINT)
    code, seconds = chat.end()
    assert heard == "you (heard): what do you know"
    assert code == 0 and seconds < 10 and "Traceback" not in "\n".join(chat.err)


@pytest.mark.slow
def test_on_a_terminal_ctrl_d_ends_a_listening_chat(sound_server: SoundServer, tmp_path: Path) -> None:
    controller, terminal = pty.openpty()
    try:
        chat = ListeningChat(["--listen", "mic"], sound_server.env, tmp_path, stdin=terminal)
        chat.wait_for(READY, on="err", timeout=START)
        os.write(controller, b"\x04")  # Ctrl-D at the prompt
        code, seconds = chat.end()
    finally:
        os.close(terminal)
        os.close(controller)
    assert code == 0 and seconds < 10 and chat.out[-1].endswith("robot: Goodbye!")


@pytest.mark.slow
def test_mic_colon_names_the_device_and_a_name_that_matches_none_lists_them(
        sound_server: SoundServer, tmp_path: Path) -> None:
    wrong = ListeningChat(["--listen", "mic:no such microphone"], sound_server.env, tmp_path)
    assert wrong.end()[0] == 1
    assert wrong.err == ["spatial-teach: no sound input device matches 'no such microphone' (the input devices here: "
                         "0 'pulse', 1 'default'); use --listen mic:NAME with one of them, or --listen FILE.wav"]
    named = ListeningChat(["--listen", "mic:pulse"], sound_server.env, tmp_path)
    assert named.wait_for(READY, on="err", timeout=START).startswith("Listening to the microphone 'pulse' (16000 Hz)")
    named.type("/quit")
    assert named.end()[0] == 0


@pytest.mark.slow
def test_a_sound_server_that_goes_away_ends_the_chat_with_one_sentence(sound_server: SoundServer, tmp_path: Path) -> None:
    chat = ListeningChat(["--listen", "mic"], sound_server.env, tmp_path)
    chat.wait_for(READY, on="err", timeout=START)
    sound_server.kill()
    code, seconds = chat.end()
    assert code == 1 and seconds < 10
    # PortAudio's ALSA layer prints its own "Expression ... failed" lines first; ours is the last
    assert chat.err[-1] == ("spatial-teach: the sound input device 'default' (16000 Hz) stopped delivering audio; "
                            "use --listen FILE.wav instead")
    assert "Traceback" not in "\n".join(chat.err)


def test_with_no_sound_server_and_no_sound_card_chat_says_so_in_one_sentence(tmp_path: Path) -> None:
    need("pocketsphinx", "speech")
    reason = missing()
    if reason:
        pytest.skip(reason)
    if own_capture_devices():
        pytest.skip(f"this machine has sound input devices of its own ({', '.join(own_capture_devices())})")
    env = client_env(f"unix:{tmp_path / 'no-server-here'}", tmp_path)  # all installed, no daemon running
    chat = ListeningChat(["--listen", "mic"], env, tmp_path)
    code, _ = chat.end(timeout=START)
    assert (code, chat.out) == (1, [])
    assert chat.err == ["spatial-teach: there is no sound input device on this machine; use --listen FILE.wav instead"]


class Interrupted(Exception):
    pass


def interrupt(signum: int, frame: object) -> None:
    raise Interrupted()


def test_a_signal_that_lands_on_another_thread_still_reaches_the_chat_waiting_for_a_line() -> None:
    """Ctrl-C goes to the process; the kernel may hand it to any thread (PortAudio's, the sound
    server client's). The chat's main thread, waiting for the next line, must still act on it."""
    from app.commands._voice_chat import WAKE, merged

    quiet = threading.Event()

    def room() -> Iterator[str]:  # a microphone in a quiet room, a person who types nothing
        quiet.wait(10)
        yield from ()

    other = threading.Thread(target=quiet.wait, args=(10,), daemon=True)
    other.start()
    previous = signal.signal(signal.SIGINT, interrupt)
    try:
        threading.Timer(0.3, signal.pthread_kill, args=(other.ident, signal.SIGINT)).start()
        t0 = time.monotonic()
        with pytest.raises(Interrupted):
            next(merged(room(), room()))
        waited = time.monotonic() - t0
    finally:
        signal.signal(signal.SIGINT, previous)
        quiet.set()
    assert waited < 0.3 + WAKE + 1.0


@pytest.mark.parametrize("rate", [44100, 48000, 22050, 8000])
def test_a_stream_resampled_block_by_block_is_the_whole_recording_resampled_at_once(rate: int) -> None:
    """For a device that does not take 16 kHz: blocks of any size, the same samples as one resample_poly."""
    rng = np.random.default_rng(rate)
    x = rng.normal(0.0, 3000.0, 2 * rate + 137)
    resampler = StreamResampler(rate)
    parts, i = [], 0
    while i < len(x):
        n = int(rng.integers(1, 3000))
        parts.append(resampler(x[i:i + n]))
        i += n
    parts.append(resampler.flush())
    streamed, whole = np.concatenate(parts), resample_poly(x, resampler.up, resampler.down)
    assert streamed.shape == whole.shape and np.max(np.abs(streamed - whole)) < 1e-6


def test_a_stream_at_16khz_is_passed_through() -> None:
    x = np.arange(5.0)
    assert np.array_equal(StreamResampler(16000)(x), x) and StreamResampler(16000).flush().size == 0
