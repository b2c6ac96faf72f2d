"""The spoken test set round-trips through the recognisers and the NLU (tests/data/speech/)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from voice.audio import read_wav, stream_frames
from voice.corpus import normalise
from voice.errors import VoiceModelError
from voice.testset import VOICES, judge, load_set

BREAKFAST = ["plate", "cup", "bowl", "milk", "cereal box", "spoon", "juice"]
SET = load_set()
BY_ID = {e.id: e for e in SET}


def understood(e, text: str, nlu) -> bool:
    return judge(e, nlu.understand(text, BREAKFAST))


def test_the_spoken_set_has_every_relation_cues_corrections_requests_and_answers() -> None:
    kinds = {e.kind for e in SET}
    assert len(SET) >= 60 and kinds == {"command", "cue", "correction", "meta", "yes", "no"}
    assert len({e.detail for e in SET if e.kind == "command"}) == 12
    assert {"joe", "slt", "rms"} <= set(VOICES)  # three speakers, two synthesisers
    for voice in VOICES:
        for condition in ("clean", "snr20", "snr10"):
            assert all(e.recording(voice, condition).exists() for e in SET)


@pytest.mark.slow
def test_clean_speech_is_understood_through_the_default_engine_and_the_nlu(sphinx, nlu) -> None:
    """Figures per condition: benchmarks/bench_speech.py. Here: no regression below the goal, 95 % (measured 100 %)."""
    right = [understood(e, sphinx.transcribe(read_wav(e.recording("joe", "clean"))).text, nlu) for e in SET]
    assert sum(right) / len(right) >= 0.95


def test_the_default_engine_is_deterministic(sphinx) -> None:
    pcm = read_wav(BY_ID["c22"].recording("joe", "snr10"))
    assert sphinx.transcribe(pcm) == sphinx.transcribe(pcm)


def test_a_command_round_trips_to_its_grounding(sphinx, nlu) -> None:
    """The recording starts at its first sound, with no lead-in: its first word, "put", is the one at risk."""
    heard = sphinx.transcribe(read_wav(BY_ID["c01"].recording("joe-slow", "clean")))
    assert heard.text.endswith("the cup to the right of the plate")
    assert understood(BY_ID["c01"], heard.text, nlu)
    assert 0.0 <= heard.confidence <= 1.0 and heard.audio.dtype == np.int16


def test_an_utterance_is_heard_at_the_frequency_warp_the_decoder_scores_best(sphinx) -> None:
    """Vocal tract length normalisation: each warp is decoded, the best path score wins (the unwarped on a tie)."""
    pcm = read_wav(BY_ID["c22"].recording("slt", "snr20"))
    raw = sphinx.front_end(pcm).tobytes()
    decodes = [sphinx.decode(raw, a) for a in sphinx.warps]
    assert sphinx.warps[0] == 1.0 and len(set(sphinx.warps)) > 1
    assert sphinx.transcribe(pcm).text == max(decodes, key=lambda r: r[0])[1]
    assert len({text for _, text, _ in decodes}) > 1  # the warp matters for this one


def test_silence_is_heard_as_nothing(sphinx) -> None:
    assert sphinx.transcribe(np.zeros(16000, np.int16)).text == ""


def test_a_long_recording_is_cut_into_its_utterances(sphinx) -> None:
    ids = ["c01", "y01", "c13", "q01", "c04"]
    gap = np.zeros(12000, np.int16)
    stream = np.concatenate([x for i in ids for x in (read_wav(BY_ID[i].recording("joe", "clean")), gap)])
    heard = list(sphinx.utterances(stream_frames(stream)))
    assert [h.text for h in heard] == [BY_ID[i].text for i in ids]
    assert all(a.start < b.start for a, b in zip(heard, heard[1:]))


def test_a_missing_domain_model_is_one_sentence_on_how_to_build_it(tmp_path: Path) -> None:
    pytest.importorskip("pocketsphinx", reason="pocketsphinx is not installed (speech extra)")
    from voice.sphinx import PocketsphinxTranscriber

    with pytest.raises(VoiceModelError, match="python -m voice.build"):
        PocketsphinxTranscriber(tmp_path).setup()


# --- whisper: skipped only when its extra is not installed; CI installs it ------------------------


@pytest.mark.slow
@pytest.mark.parametrize("uid", ["c22", "c34", "q06"])
def test_whisper_understands_speech_in_10_db_noise(whisper, nlu, uid: str) -> None:
    e = BY_ID[uid]
    assert understood(e, whisper.transcribe(read_wav(e.recording("joe", "snr10"))).text, nlu)


@pytest.mark.slow
def test_whisper_s_n_best_are_re_ranked_with_the_domain_language_model(whisper, nlu) -> None:
    """Whisper's own first choice is "put the spin closer to the bowl"; "spoon", a few places down, is the domain's word."""
    e = BY_ID["c29"]
    pcm = read_wav(e.recording("joe", "clean"))
    ranked = [normalise(text) for _, _, text in whisper.nbest(pcm.astype(np.float32) / 32768.0)]
    assert ranked[0] != e.text and e.text in ranked
    assert whisper.transcribe(pcm).text == e.text


def test_whisper_refuses_a_model_file_other_than_the_pinned_one(tmp_path: Path, monkeypatch) -> None:
    pytest.importorskip("faster_whisper", reason="faster-whisper is not installed (whisper extra)")
    import voice.whisper as vw

    (tmp_path / "model.bin").write_bytes(b"not tiny.en")
    monkeypatch.setattr(vw, "model_dir", lambda: tmp_path)
    with pytest.raises(VoiceModelError, match="not the pinned tiny.en model"):
        vw.WhisperTranscriber().setup()
