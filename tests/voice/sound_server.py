"""A real sound input device for the tests: a PulseAudio daemon of the test's own, playing recordings.

The daemon runs as the current user in a temporary directory, with no modules but a native
protocol socket and a `module-pipe-source` set as the default source. A "room" thread writes
16 kHz mono 16-bit samples into the source's FIFO at the pace of real time: silence, and the
recordings `play` is given. A chat that is given `env` (PULSE_SERVER and a client.conf without
autospawn) hears that room the way it hears a desktop's microphone: sounddevice -> PortAudio ->
ALSA's "default" device -> ALSA's pulse plugin -> the daemon. The samples arrive bit for bit as
written (they are not resampled: the source is at 16 kHz, as the chat asks).
"""

from __future__ import annotations

import ctypes.util
import glob
import importlib.util
import os
import queue
import shutil
import subprocess
import threading
import time
from pathlib import Path

import numpy as np

from voice.audio import SAMPLE_RATE

CHUNK = 800
"""Samples the room writes at a time: 50 ms, 1,600 bytes, below PIPE_BUF, so each write is whole or not at all."""
INSTALL = "apt-get install pulseaudio libportaudio2; .ci/run installs them"


def missing() -> str | None:
    """Why a test cannot have a sound server here (one line), or None."""
    if importlib.util.find_spec("sounddevice") is None:
        return 'sounddevice is not installed (pip install -e ".[speech]")'
    if ctypes.util.find_library("portaudio") is None:
        return f"PortAudio is not installed ({INSTALL})"
    if shutil.which("pulseaudio") is None:
        return f"pulseaudio is not installed ({INSTALL})"
    if not any(glob.glob(f"{d}/alsa-lib/libasound_module_pcm_pulse.so") for d in ("/usr/lib/*", "/usr/lib", "/usr/lib64")):
        return f"ALSA's pulse plugin is not installed (apt-get install libasound2-plugins; {INSTALL})"
    return None


def own_capture_devices() -> list[str]:
    """The machine's own sound cards' capture devices (a test of 'no device' cannot run where there are some)."""
    return sorted(glob.glob("/dev/snd/pcmC*D*c"))


def client_env(server: str, directory: Path) -> dict[str, str]:
    """What a client needs to reach `server` and nothing else: no autospawn of a daemon of its own."""
    conf = directory / "client.conf"
    conf.write_text("autospawn = no\n")
    return {"PULSE_SERVER": server, "PULSE_CLIENTCONFIG": str(conf)}


class SoundServer:
    """A PulseAudio daemon with one capture device, `fixture`, fed by a room thread (see the module)."""

    def __init__(self, directory: Path, rate: int = SAMPLE_RATE) -> None:
        self.directory = Path(directory)
        self.rate = rate
        self.socket = self.directory / "native"
        self.fifo = self.directory / "fixture.fifo"
        self.log = self.directory / "pulseaudio.log"
        self.process: subprocess.Popen[bytes] | None = None
        self._recordings: queue.Queue[tuple[np.ndarray, threading.Event]] = queue.Queue()
        self._stop = threading.Event()
        self._room: threading.Thread | None = None

    @property
    def env(self) -> dict[str, str]:
        return client_env(f"unix:{self.socket}", self.directory)

    def start(self, timeout: float = 30.0) -> SoundServer:
        self.directory.mkdir(parents=True, exist_ok=True)
        (self.directory / "runtime").mkdir(exist_ok=True)
        script = self.directory / "default.pa"
        script.write_text(
            f"load-module module-native-protocol-unix socket={self.socket} auth-anonymous=1\n"
            f"load-module module-pipe-source source_name=fixture file={self.fifo} format=s16le rate={self.rate} channels=1\n"
            "set-default-source fixture\n")
        env = {**os.environ, "HOME": str(self.directory), "XDG_RUNTIME_DIR": str(self.directory / "runtime"),
               "XDG_CONFIG_HOME": str(self.directory / "config"), "PULSE_RUNTIME_PATH": str(self.directory / "runtime")}
        env.pop("PULSE_SERVER", None)
        with open(self.log, "wb") as log:
            self.process = subprocess.Popen(
                ["pulseaudio", "-n", "-F", str(script), "--daemonize=no", "--exit-idle-time=-1", "--use-pid-file=no",
                 "--log-target=stderr", "--log-level=warning"],
                stdin=subprocess.DEVNULL, stdout=log, stderr=log, env=env, start_new_session=True)
        deadline = time.monotonic() + timeout
        while not (self.socket.exists() and self.fifo.exists()):
            if self.process.poll() is not None or time.monotonic() > deadline:
                self.stop()
                raise RuntimeError(f"pulseaudio did not start: {self.log.read_text(errors='replace')[-2000:]}")
            time.sleep(0.05)
        self._room = threading.Thread(target=self._play_room, daemon=True)
        self._room.start()
        return self

    def play(self, pcm: np.ndarray, *, wait: bool = True) -> None:
        """Say `pcm` (16 kHz mono int16) into the room; with `wait`, return once it has been played."""
        done = threading.Event()
        self._recordings.put((np.asarray(pcm, np.int16), done))
        if wait and not done.wait(timeout=len(pcm) / SAMPLE_RATE + 30):
            raise TimeoutError("the room did not play the recording")

    def _play_room(self) -> None:
        fd = os.open(self.fifo, os.O_WRONLY | os.O_NONBLOCK)  # the daemon holds the FIFO open for reading
        silence = np.zeros(CHUNK, np.int16).tobytes()
        step = CHUNK / self.rate
        due = time.monotonic()
        playing: list[bytes] = []
        current: threading.Event | None = None
        try:
            while not self._stop.is_set():
                if not playing:
                    if current is not None:
                        current.set()
                        current = None
                    try:
                        pcm, current = self._recordings.get_nowait()
                        playing = [pcm[i:i + CHUNK].tobytes() for i in range(0, len(pcm), CHUNK)]
                    except queue.Empty:
                        pass
                chunk = playing[0] if playing else silence
                try:
                    os.write(fd, chunk)
                    if playing:
                        playing.pop(0)
                except BlockingIOError:  # nobody records: the source does not read, silence is lost (speech waits)
                    pass
                except BrokenPipeError:  # the daemon is gone
                    return
                due += step
                time.sleep(max(0.0, due - time.monotonic()))
        finally:
            os.close(fd)

    def kill(self) -> None:
        """The daemon goes away at once (SIGKILL), as a sound server that crashes."""
        if self.process is not None and self.process.poll() is None:
            self.process.kill()
            self.process.wait(timeout=30)

    def stop(self) -> None:
        self._stop.set()
        if self._room is not None:
            self._room.join(timeout=5)
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=10)

    def __enter__(self) -> SoundServer:
        return self.start() if self.process is None else self

    def __exit__(self, *exc: object) -> None:
        self.stop()
