"""The robot's voice: espeak-ng (Debian package `espeak-ng`), run as a program.

espeak-ng speaks a reply in ~40 ms, which keeps the dialogue snappy. It writes a WAV to
stdout; that is resampled to our 16 kHz format, then played with `aplay` (alsa-utils) when
there is a sound device, or written to a directory (`--speak-to DIR`).
"""

from __future__ import annotations

import io
import re
import shutil
import subprocess
from pathlib import Path
from typing import Iterable

import numpy as np

from agent.core.outputs import check_output, check_output_dir
from voice.audio import SAMPLE_RATE, read_wav, wav_bytes, write_wav
from voice.errors import AudioError, SpeakerError


MAX_TEXT_CHARS = 2_000
"""The longest text spoken at once: the robot's longest reply is a few hundred characters."""


class EspeakSpeaker:
    """A Speaker (agent.core.ports). With `out_dir`, each reply is written as NNN.wav there instead of played."""

    def __init__(self, *, voice: str = "en-us", words_per_minute: int = 165, out_dir: str | Path | None = None,
                 program: str = "espeak-ng") -> None:
        self.voice = voice
        self.words_per_minute = words_per_minute
        self.out_dir = Path(out_dir) if out_dir is not None else None
        self.program = program
        self.written: list[Path] = []
        self._first = 1
        """The number of the first reply written to out_dir: after every NNN.wav already there, which are kept."""
        self._exe: str | None = None

    def setup(self) -> None:
        self._exe = shutil.which(self.program)
        if self._exe is None:
            raise SpeakerError(f"{self.program} is not installed (apt-get install espeak-ng)")
        if self.out_dir is not None:
            check_output_dir(self.out_dir).mkdir(exist_ok=True)
            taken = [int(p.stem) for p in self.out_dir.iterdir() if re.fullmatch(r"[0-9]{3,9}\.wav", p.name)]
            self._first = max(taken, default=0) + 1

    def synthesise(self, text: str) -> np.ndarray:
        if len(text) > MAX_TEXT_CHARS:  # 131 KB of text made espeak-ng write 4.4 GB of audio
            raise SpeakerError(f"that is {len(text):,} characters; the robot says at most {MAX_TEXT_CHARS:,} at a time")
        if self._exe is None:
            self.setup()
        assert self._exe is not None
        done = subprocess.run([self._exe, "-v", self.voice, "-s", str(self.words_per_minute), "--stdout", text],
                              capture_output=True, timeout=30, check=False)
        if done.returncode != 0 or not done.stdout:
            raise SpeakerError(f"{self.program} failed: {done.stderr.decode(errors='replace').strip() or done.returncode}")
        try:
            return read_wav(io.BytesIO(done.stdout))
        except AudioError as e:
            raise SpeakerError(f"{self.program} wrote no readable audio ({e})") from None

    def speak(self, text: str) -> np.ndarray:
        pcm = self.synthesise(text)
        if self.out_dir is not None:
            path = self.out_dir / f"{self._first + len(self.written):03d}.wav"
            self.written.append(write_wav(path, pcm))
        else:
            play(pcm)
        return pcm

    def write(self, text: str, path: str | Path, protect: Iterable[str | Path] = ()) -> Path:
        """Say `text` into the WAV file `path` (checked before synthesis: never over `protect`, the memory)."""
        check_output(path, "wav", protect)
        return write_wav(path, self.synthesise(text), protect=protect)


def player() -> str:
    """The audio player, aplay; SpeakerError if it is not installed."""
    exe = shutil.which("aplay")
    if exe is None:
        raise SpeakerError("there is no audio player (aplay) here (apt-get install alsa-utils)")
    return exe


def play(pcm: np.ndarray) -> None:
    """Play samples on the default sound device with aplay; returns once they have been played.

    SpeakerError (the reason, for the caller to add what to do instead) if they cannot be.
    """
    exe = player()
    try:
        done = subprocess.run([exe, "-q", "-"], input=wav_bytes(pcm), capture_output=True,
                              timeout=len(pcm) / SAMPLE_RATE + 30, check=False)
    except subprocess.TimeoutExpired:
        raise SpeakerError("the sound device stopped playing") from None
    if done.returncode != 0:
        raise SpeakerError("there is no sound device to play on")
