"""Make the committed fixtures from synthesise.py's raw recordings: 16 kHz, trimmed, clean and noisy.

    .venv/bin/python tests/data/speech/mix.py /tmp/speech-raw

For each voice directory in RAW and each utterance: <voice>/clean/<id>.wav, and the same with
noise at 20 and 10 dB SNR (<voice>/snr20, <voice>/snr10). The noise is seeded and made here:
pink noise plus a babble of other utterances played backwards (speech-like, but no words),
so the noisy sets are reproducible from the clean ones.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from voice.audio import SAMPLE_RATE, mix_at_snr, read_wav, to_int16, write_wav

HERE = Path(__file__).resolve().parent
CONDITIONS = {"snr20": 20.0, "snr10": 10.0}
MARGIN = 0.2
"""Seconds of the original silence kept before and after the speech."""


def trim(pcm: np.ndarray, threshold: float = 0.02) -> np.ndarray:
    """Cut leading and trailing silence (below `threshold` of the peak), keeping MARGIN of it."""
    x = np.abs(pcm.astype(np.float64))
    loud = np.flatnonzero(x > threshold * max(x.max(), 1.0))
    if loud.size == 0:
        return pcm
    pad = int(MARGIN * SAMPLE_RATE)
    return pcm[max(loud[0] - pad, 0): loud[-1] + pad]


def pink_noise(n: int, rng: np.random.Generator) -> np.ndarray:
    """1/f noise by shaping white noise's spectrum (pure)."""
    spectrum = np.fft.rfft(rng.standard_normal(n))
    f = np.fft.rfftfreq(n)
    f[0] = f[1]
    return np.fft.irfft(spectrum / np.sqrt(f), n)


def noise_for(n: int, others: list[np.ndarray], rng: np.random.Generator) -> np.ndarray:
    """Pink noise plus three reversed other utterances (babble) at half its power."""
    pink = pink_noise(n, rng)
    babble = np.zeros(n)
    for k in rng.choice(len(others), size=min(3, len(others)), replace=False):
        b = others[int(k)][::-1].astype(np.float64)
        babble += np.resize(b, n)
    babble *= np.sqrt(0.5 * np.mean(pink ** 2) / max(np.mean(babble ** 2), 1e-12))
    return pink + babble


def main(raw: Path, out: Path = HERE, seed: int = 0) -> None:
    for voice_dir in sorted(p for p in raw.iterdir() if p.is_dir()):
        clean = {f.stem: trim(read_wav(f)) for f in sorted(voice_dir.glob("*.wav"))}
        ids = sorted(clean)
        for uid in ids:
            write_wav(out / voice_dir.name / "clean" / f"{uid}.wav", clean[uid])
        for condition, snr in CONDITIONS.items():
            rng = np.random.default_rng([seed, int(snr)])
            for uid in ids:
                others = [clean[o] for o in ids if o != uid]
                noisy = mix_at_snr(clean[uid], noise_for(len(clean[uid]), others, rng), snr)
                write_wav(out / voice_dir.name / condition / f"{uid}.wav", to_int16(noisy))
        print(f"{voice_dir.name}: {len(ids)} utterances x {1 + len(CONDITIONS)} conditions")


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "/tmp/speech-raw"))
