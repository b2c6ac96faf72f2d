"""The front end takes steady noise out of a recording and leaves clean speech as it was."""

from __future__ import annotations

import numpy as np

from voice.audio import SAMPLE_RATE, read_wav
from voice.denoise import Denoiser
from voice.testset import load_set

C01 = next(e for e in load_set() if e.id == "c01")


def power_db(x: np.ndarray) -> float:
    return float(10 * np.log10(np.mean(x.astype(np.float64) ** 2) + 1e-12))


def test_at_full_gain_the_audio_comes_back_sample_for_sample() -> None:
    pcm = read_wav(C01.recording("joe", "snr10"))
    assert np.array_equal(Denoiser(floor=1.0)(pcm), pcm)


def test_steady_noise_between_bursts_of_sound_is_lowered_by_more_than_10_db() -> None:
    rng = np.random.default_rng(0)
    t = np.arange(3 * SAMPLE_RATE) / SAMPLE_RATE
    tone = 8000 * np.sin(2 * np.pi * 440 * t) * ((t % 1.0) < 0.5)  # half a second on, half off
    noise = 300 * rng.standard_normal(len(t))
    out = Denoiser()(np.round(tone + noise).astype(np.int16)).astype(np.float64)
    off = (t % 1.0) > 0.6
    assert power_db(noise[off]) - power_db(out[off]) > 10
    on = ((t % 1.0) > 0.1) & ((t % 1.0) < 0.4)
    assert abs(power_db(out[on]) - power_db(tone[on])) < 1  # the sound itself keeps its level


def test_clean_speech_is_all_but_unchanged() -> None:
    pcm = read_wav(C01.recording("slt", "clean"))
    out = Denoiser()(pcm)
    assert power_db(pcm) - power_db(pcm.astype(np.float64) - out) > 40  # what was taken out is 40 dB below the speech


def test_the_output_is_int16_of_the_same_length_and_the_same_each_time() -> None:
    pcm = read_wav(C01.recording("joe", "snr20"))
    out = Denoiser()(pcm)
    assert out.dtype == np.int16 and len(out) == len(pcm) and np.array_equal(out, Denoiser()(pcm))


def test_a_recording_too_short_to_estimate_noise_from_is_passed_through() -> None:
    pcm = np.arange(1000, dtype=np.int16)
    assert np.array_equal(Denoiser()(pcm), pcm)
