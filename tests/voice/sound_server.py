"""A real sound device for the tests: a PulseAudio daemon of the test's own, playing recordings, hearing what is played.

The daemon runs as the current user in a temporary directory, with no modules but a native
protocol socket, a `module-pipe-source` set as the default source and a `module-pipe-sink` set
as the default sink. A "room" thread writes
16 kHz mono 16-bit samples into the source's FIFO at the pace of real time: silence, and the
recordings `play` is given. A chat that is given `env` (PULSE_SERVER and a client.conf without
autospawn) hears that room the way it hears a desktop's microphone: sounddevice -> PortAudio ->
ALSA's "default" device -> ALSA's pulse plugin -> the daemon. The samples arrive bit for bit as
written (they are not resampled: the source is at 16 kHz, as the chat asks).

The other way, a "loudspeaker" thread reads what the default sink plays from its FIFO, 16 kHz
mono 16-bit, paced by the daemon's clock (`use_system_clock_for_timing`): silence (zeros) while
nothing plays, so `played()` is a recording of the room's loudspeaker since the daemon started.
A chat's `--speak` reaches it the way it reaches a desktop's: aplay -> ALSA's "default" device
-> ALSA's pulse plugin -> the daemon; a 16 kHz reply arrives bit for bit as played.

Both ways, ALSA's "default" device is the daemon because of the `pulseaudio` package's ALSA
configuration (/etc/alsa/conf.d/99-pulse.conf): while a PulseAudio server is reachable (here,
through PULSE_SERVER), ALSA's default PCM is the pulse plugin; without one, ALSA's own default
(a sound card), which a machine without one does not have.
"""

from __future__ import annotations

import ctypes.util
import glob
import importlib.util
import os
import queue
import select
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
PLAYER = "aplay is not installed (apt-get install alsa-utils; .ci/run installs it)"


def _missing_server() -> str | None:
    """Why there can be no test sound server here (one line), or None."""
    if shutil.which("pulseaudio") is None:
        return f"pulseaudio is not installed ({INSTALL})"
    if not any(glob.glob(f"{d}/alsa-lib/libasound_module_pcm_pulse.so") for d in ("/usr/lib/*", "/usr/lib", "/usr/lib64")):
        return f"ALSA's pulse plugin is not installed (apt-get install libasound2-plugins; {INSTALL})"
    return None


def missing_player() -> str | None:
    """Why a test cannot play into a sound server here (one line), or None."""
    return _missing_server() or (PLAYER if shutil.which("aplay") is None else None)


def missing() -> str | None:
    """Why a test cannot have a sound server here (one line), or None."""
    if importlib.util.find_spec("sounddevice") is None:
        return 'sounddevice is not installed (pip install -e ".[speech]")'
    if ctypes.util.find_library("portaudio") is None:
        return f"PortAudio is not installed ({INSTALL})"
    return _missing_server()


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
        self.loudspeaker_fifo = self.directory / "loudspeaker.fifo"
        self.log = self.directory / "pulseaudio.log"
        self.process: subprocess.Popen[bytes] | None = None
        self._recordings: queue.Queue[tuple[np.ndarray, threading.Event]] = queue.Queue()
        self._stop = threading.Event()
        self._room: threading.Thread | None = None
        self._played = bytearray()
        self._played_lock = threading.Lock()
        self._loudspeaker: threading.Thread | None = None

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
            "set-default-source fixture\n"
            f"load-module module-pipe-sink sink_name=loudspeaker file={self.loudspeaker_fifo} format=s16le "
            f"rate={self.rate} channels=1 use_system_clock_for_timing=yes\n"
            "set-default-sink loudspeaker\n")
        env = {**os.environ, "HOME": str(self.directory), "XDG_RUNTIME_DIR": str(self.directory / "runtime"),
               "XDG_CONFIG_HOME": str(self.directory / "config"), "PULSE_RUNTIME_PATH": str(self.directory / "runtime")}
        env.pop("PULSE_SERVER", None)
        with open(self.log, "wb") as log:
            self.process = subprocess.Popen(
                ["pulseaudio", "-n", "-F", str(script), "--daemonize=no", "--exit-idle-time=-1", "--use-pid-file=no",
                 "--log-target=stderr", "--log-level=warning"],
                stdin=subprocess.DEVNULL, stdout=log, stderr=log, env=env, start_new_session=True)
        deadline = time.monotonic() + timeout
        while not (self.socket.exists() and self.fifo.exists() and self.loudspeaker_fifo.exists()):
            if self.process.poll() is not None or time.monotonic() > deadline:
                self.stop()
                raise RuntimeError(f"pulseaudio did not start: {self.log.read_text(errors='replace')[-2000:]}")
            time.sleep(0.05)
        self._room = threading.Thread(target=self._play_room, daemon=True)
        self._room.start()
        self._loudspeaker = threading.Thread(target=self._hear_loudspeaker, daemon=True)
        self._loudspeaker.start()
        return self

    def played(self) -> np.ndarray:
        """Everything the default sink has played so far (16 kHz mono int16), silence included."""
        with self._played_lock:
            return np.frombuffer(bytes(self._played[:len(self._played) // 2 * 2]), np.int16)

    def _hear_loudspeaker(self) -> None:
        fd = os.open(self.loudspeaker_fifo, os.O_RDONLY | os.O_NONBLOCK)  # the daemon holds it open for writing
        try:
            while not self._stop.is_set():
                ready, _, _ = select.select([fd], [], [], 0.1)
                if not ready:
                    continue
                data = os.read(fd, 65536)
                if not data:  # the daemon is gone
                    return
                with self._played_lock:
                    self._played += data
        finally:
            os.close(fd)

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
        for thread in (self._room, self._loudspeaker):
            if thread is not None:
                thread.join(timeout=5)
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
