"""Frames from a sound device (`--listen mic`), with a clear sentence when there is none.

Uses the `sounddevice` package if it is installed (it needs PortAudio: Debian libportaudio2)
and an input device exists; this machine class usually has neither, so the error says so.
"""

from __future__ import annotations

from typing import Iterator

import numpy as np

from voice.audio import SAMPLE_RATE
from voice.errors import NoMicrophone


def microphone_frames(frame_samples: int = 480) -> Iterator[np.ndarray]:
    """16 kHz mono int16 frames from the default input device, until interrupted."""
    try:
        import sounddevice  # type: ignore[import-not-found]
    except (ImportError, OSError):
        raise NoMicrophone("no microphone support here (pip install sounddevice, apt-get install libportaudio2); "
                           "use --listen FILE.wav instead") from None
    try:
        device = sounddevice.query_devices(kind="input")
    except Exception:
        device = None
    if not device:
        raise NoMicrophone("there is no sound input device on this machine; use --listen FILE.wav instead")
    with sounddevice.InputStream(samplerate=SAMPLE_RATE, channels=1, dtype="int16", blocksize=frame_samples) as stream:
        while True:
            block, _ = stream.read(frame_samples)
            yield np.asarray(block, dtype=np.int16).reshape(-1)
