"""16 kHz mono PCM in and out, and noise mixed at the SNR asked for."""

from __future__ import annotations

import struct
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
    with pytest.raises(AudioError, match="is not a WAV file"):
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


def _wav(tag: int, channels: int, rate: int, bits: int, samples: bytes, extensible: bool = False) -> bytes:
    """A WAV file written by hand, so its header can say anything."""
    block = channels * bits // 8
    fmt = struct.pack("<HHIIHH", 0xFFFE if extensible else tag, channels, rate, (rate * block) & 0xFFFFFFFF, block, bits)
    if extensible:  # cbSize, valid bits, channel mask, then the sub-format GUID (its first two bytes: the tag)
        fmt += struct.pack("<HHI", 22, bits, 0) + struct.pack("<H", tag) + b"\x00\x00\x00\x00\x10\x00\x80\x00\x00\xaa\x00\x38\x9b\x71"
    body = b"WAVE" + b"fmt " + struct.pack("<I", len(fmt)) + fmt + b"data" + struct.pack("<I", len(samples)) + samples
    return b"RIFF" + struct.pack("<I", len(body)) + body


TONE = np.sin(np.linspace(0, 200 * np.pi, 16000))
"""One second of a 100 Hz tone at full scale, at 16 kHz."""


@pytest.mark.parametrize("extensible", [False, True])
def test_a_float32_wav_is_read_as_the_same_sound(tmp_path: Path, extensible: bool) -> None:
    path = tmp_path / "float.wav"
    path.write_bytes(_wav(3, 1, 16000, 32, (0.5 * TONE).astype("<f4").tobytes(), extensible))
    pcm = read_wav(path)
    assert len(pcm) == 16000 and abs(int(pcm.max()) - 16384) <= 2


def test_an_extensible_16_bit_stereo_wav_is_mixed_down(tmp_path: Path) -> None:
    left = (10000 * TONE).astype("<i2")
    path = tmp_path / "stereo.wav"
    path.write_bytes(_wav(1, 2, 16000, 16, np.stack([left, left], axis=1).tobytes(), extensible=True))
    assert np.array_equal(read_wav(path), left)


def test_a_24_bit_wav_is_read(tmp_path: Path) -> None:
    v = (1_000_000 * TONE).astype(np.int32)
    raw = np.stack([v & 0xFF, (v >> 8) & 0xFF, (v >> 16) & 0xFF], axis=1).astype(np.uint8).tobytes()
    path = tmp_path / "deep.wav"
    path.write_bytes(_wav(1, 1, 16000, 24, raw))
    assert np.abs(read_wav(path).astype(float) - v / 256.0).max() <= 1


@pytest.mark.parametrize("rate", [0, 1, 999, 4294967295])
def test_an_absurd_sample_rate_is_refused_before_anything_is_allocated(tmp_path: Path, rate: int) -> None:
    path = tmp_path / "odd.wav"
    path.write_bytes(_wav(1, 1, rate, 16, b"\x00\x01" * 1000))
    with pytest.raises(AudioError, match=f"a sample rate of {rate} Hz; 1000 to 384000 Hz are read"):
        read_wav(path)


def test_a_zero_byte_wav_says_it_is_empty(tmp_path: Path) -> None:
    path = tmp_path / "none.wav"
    path.write_bytes(b"")
    with pytest.raises(AudioError, match=r"is empty \(0 bytes\), not a WAV file"):
        read_wav(path)


def test_a_recording_longer_than_ten_minutes_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "long.wav"
    path.write_bytes(_wav(1, 1, 1000, 16, b"\x00\x00" * 601_000))
    with pytest.raises(AudioError, match="is 601 s long; at most 600 s are read"):
        read_wav(path)
