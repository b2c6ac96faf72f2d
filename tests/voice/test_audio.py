"""16 kHz mono PCM in and out, and noise mixed at the SNR asked for."""

from __future__ import annotations

import wave
from pathlib import Path

import numpy as np
import pytest

from voice.audio import SAMPLE_RATE, frames, mix_at_snr, read_wav, write_wav
from voice.errors import AudioError


def test_a_written_wav_reads_back_sample_for_sample(tmp_path: Path) -> None:
    pcm = (np.sin(np.arange(SAMPLE_RATE) / 10) * 8000).astype(np.int16)
    assert np.array_equal(read_wav(write_wav(tmp_path / "a.wav", pcm)), pcm)


def test_stereo_at_another_rate_becomes_16khz_mono(tmp_path: Path) -> None:
    path = tmp_path / "stereo.wav"
    with wave.open(str(path), "wb") as w:
        w.setnchannels(2)
        w.setsampwidth(2)
        w.setframerate(8000)
        w.writeframes(np.full((8000, 2), 1000, np.int16).tobytes())
    pcm = read_wav(path)
    assert pcm.dtype == np.int16 and len(pcm) == SAMPLE_RATE
    assert abs(int(np.median(pcm)) - 1000) <= 2


def test_a_file_that_is_not_a_wav_is_refused_in_one_sentence(tmp_path: Path) -> None:
    path = tmp_path / "notes.wav"
    path.write_text("put the cup right of the plate")
    with pytest.raises(AudioError, match="is not a PCM WAV file"):
        read_wav(path)


def test_an_empty_wav_is_refused(tmp_path: Path) -> None:
    with pytest.raises(AudioError, match="holds no audio"):
        read_wav(write_wav(tmp_path / "empty.wav", np.zeros(0, np.int16)))


@pytest.mark.parametrize("snr", [20.0, 10.0])
def test_noise_is_mixed_at_the_signal_to_noise_ratio_asked(snr: float) -> None:
    rng = np.random.default_rng(0)
    speech = (rng.standard_normal(16000) * 3000).astype(np.int16)
    noise = rng.standard_normal(16000)
    mixed = mix_at_snr(speech, noise, snr).astype(float) - speech
    measured = 10 * np.log10(np.mean(speech.astype(float) ** 2) / np.mean(mixed ** 2))
    assert measured == pytest.approx(snr, abs=0.1)


def test_frames_cover_the_signal_and_pad_the_last_one() -> None:
    out = frames(np.arange(10, dtype=np.int16), 4)
    assert [len(f) for f in out] == [4, 4, 4] and list(out[-1]) == [8, 9, 0, 0]
