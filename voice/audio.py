"""16 kHz mono 16-bit PCM: reading, writing and converting WAV files (stdlib wave + numpy).

Every part of voice/ works on this one format (int16 numpy arrays at SAMPLE_RATE), so a
recogniser, the endpointer and the recordings agree on what a sample is.
"""

from __future__ import annotations

from pathlib import Path
from typing import BinaryIO, Iterable

import numpy as np

from agent.core.audio import SAMPLE_RATE, wav_bytes
from agent.core.outputs import check_output, write_binary_atomically
from voice.wav import read_pcm

__all__ = ["SAMPLE_RATE", "LEAD", "duration", "frames", "mix_at_snr", "read_wav", "resample", "stream_frames", "to_int16", "wav_bytes", "write_wav"]


def read_wav(path: str | Path | BinaryIO) -> np.ndarray:
    """The file's audio as 16 kHz mono int16: any PCM or float WAV (voice.wav), channels mixed down, other rates resampled."""
    x, rate = read_pcm(path)
    return to_int16(resample(x, rate))


def resample(x: np.ndarray, rate: int, target: int = SAMPLE_RATE) -> np.ndarray:
    """Polyphase resampling of a float signal from `rate` to `target` Hz."""
    if rate == target:
        return x
    from scipy.signal import resample_poly  # here: importing scipy.signal takes seconds on a loaded machine

    g = np.gcd(rate, target)
    return resample_poly(x, target // g, rate // g)


def to_int16(x: np.ndarray) -> np.ndarray:
    return np.clip(np.round(x), -32768, 32767).astype(np.int16)


def write_wav(path: str | Path, pcm: np.ndarray, rate: int = SAMPLE_RATE, protect: Iterable[str | Path] = ()) -> Path:
    """Write the samples as a WAV file through the output door: never over the memory (`protect`) or a
    file that is not a WAV, never through a link, atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    check_output(path, "wav", protect)
    write_binary_atomically(path, wav_bytes(pcm, rate))
    return path


def duration(pcm: np.ndarray, rate: int = SAMPLE_RATE) -> float:
    return len(pcm) / rate


def frames(pcm: np.ndarray, size: int) -> list[np.ndarray]:
    """The signal cut into consecutive frames of `size` samples (the last one zero-padded)."""
    pad = (-len(pcm)) % size
    padded = np.concatenate([pcm, np.zeros(pad, dtype=pcm.dtype)]) if pad else pcm
    return [padded[i:i + size] for i in range(0, len(padded), size)]


LEAD = 0.5
"""Seconds of silence put around a recording streamed to the endpointer, which needs some to start."""


def stream_frames(pcm: np.ndarray, size: int = 1600) -> list[np.ndarray]:
    """A recording as the frames of a live stream, with LEAD seconds of silence before and after."""
    pad = np.zeros(int(LEAD * SAMPLE_RATE), np.int16)
    return frames(np.concatenate([pad, np.asarray(pcm, np.int16), pad]), size)


def mix_at_snr(speech: np.ndarray, noise: np.ndarray, snr_db: float) -> np.ndarray:
    """`speech` plus `noise` scaled so the speech-to-noise power ratio is `snr_db` (pure)."""
    s = speech.astype(np.float64)
    n = np.resize(noise.astype(np.float64), s.shape)
    ps, pn = float(np.mean(s ** 2)), float(np.mean(n ** 2))
    if pn == 0.0 or ps == 0.0:
        return to_int16(s)
    scale = np.sqrt(ps / (pn * 10 ** (snr_db / 10)))
    return to_int16(s + scale * n)
