"""A noise-robust front end: steady background noise taken out of a recording before it is recognised (pure).

The noise's power spectrum is the mean of the recording's quietest frames (an utterance cut
by the endpointer, or a fixture, has some non-speech in it), and each short-time spectrum is
scaled by a Wiener gain with a decision-directed a priori SNR (Ephraim & Malah 1984), floored
so that what remains of the noise stays smooth rather than "musical". On a clean recording
the quiet frames hold next to nothing, the gains are ~1 and the audio is all but unchanged.
The settings were chosen on voice "joe" (docs/speech.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from voice.audio import to_int16


@dataclass(frozen=True)
class Denoiser:
    """Wiener-filter noise reduction; called on int16 PCM, it returns int16 PCM of the same length."""

    frame: int = 512
    """Samples per analysis frame (32 ms at 16 kHz); frames overlap by half."""
    quiet: float = 0.05
    """Share of the frames, the quietest by energy, whose mean power spectrum is taken as the noise's."""
    smoothing: float = 0.9
    """Weight of the previous frame's clean estimate in the a priori SNR (decision-directed)."""
    floor: float = 0.1
    """Least gain (-20 dB): noise is lowered, never cut to holes."""

    def __call__(self, pcm: np.ndarray) -> np.ndarray:
        x = np.asarray(pcm, dtype=np.float64)
        n, hop = self.frame, self.frame // 2
        if len(x) < 4 * n:
            return np.asarray(pcm, dtype=np.int16)
        window = np.sqrt(np.hanning(n + 1)[:n])  # periodic sqrt-Hann: analysis times synthesis sums to one
        padded = np.concatenate([np.zeros(hop), x, np.zeros((-len(x)) % hop + hop)])
        count = (len(padded) - n) // hop + 1
        idx = np.arange(n)[None, :] + hop * np.arange(count)[:, None]
        spectra = np.fft.rfft(padded[idx] * window, axis=1)
        power = np.abs(spectra) ** 2
        quietest = np.argsort(power.sum(axis=1), kind="stable")[: max(int(self.quiet * count), 3)]
        noise = power[quietest].mean(axis=0) + 1e-10
        gains = np.empty_like(power)
        clean = np.zeros(power.shape[1])  # the previous frame's estimated clean power
        for t in range(count):
            prior = self.smoothing * clean / noise + (1 - self.smoothing) * np.maximum(power[t] / noise - 1.0, 0.0)
            gains[t] = np.maximum(prior / (1.0 + prior), self.floor)
            clean = gains[t] ** 2 * power[t]
        out = np.zeros(len(padded))
        np.add.at(out, idx, np.fft.irfft(spectra * gains, n, axis=1) * window)
        return to_int16(out[hop: hop + len(x)])
