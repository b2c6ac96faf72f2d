"""The robot's voice: espeak-ng, written as 16 kHz mono WAV (skipped where espeak-ng is absent)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from voice.audio import SAMPLE_RATE, read_wav
from voice.errors import SpeakerError
from voice.espeak import EspeakSpeaker


def test_a_reply_is_spoken_as_16khz_samples(espeak) -> None:
    pcm = EspeakSpeaker().synthesise("You want the cup right of the plate?")
    assert pcm.dtype == np.int16 and 0.8 * SAMPLE_RATE < len(pcm) < 5 * SAMPLE_RATE
    assert np.abs(pcm).max() > 1000


def test_speaking_to_a_directory_writes_one_file_per_reply(espeak, tmp_path: Path) -> None:
    speaker = EspeakSpeaker(out_dir=tmp_path / "replies")
    speaker.setup()
    speaker.speak("Done.")
    speaker.speak("Thanks.")
    assert [p.name for p in sorted((tmp_path / "replies").iterdir())] == ["001.wav", "002.wav"]
    assert len(read_wav(tmp_path / "replies" / "001.wav")) > 0


def test_a_missing_program_is_one_sentence_on_how_to_get_it() -> None:
    with pytest.raises(SpeakerError, match="apt-get install espeak-ng"):
        EspeakSpeaker(program="no-such-espeak").setup()


def test_a_text_too_long_to_say_is_refused_before_espeak_runs() -> None:
    with pytest.raises(SpeakerError, match="the robot says at most 2,000 at a time"):
        EspeakSpeaker(program="no-such-espeak").synthesise("put the cup right of the plate " * 5000)
