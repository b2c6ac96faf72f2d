"""The recogniser knows the scene: the objects on the table are preferred, the others still heard (issue 13)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest

from agent.core.ports import HearsScene, Heard, tell_scene
from voice.audio import read_wav
from voice.corpus import normalise
from voice.language_model import BackoffModel
from voice.scene import SceneWords
from voice.sphinx import LM_FILE, MODEL_DIR
from voice.testset import load_set

BREAKFAST = ["plate", "cup", "bowl", "milk", "cereal box", "spoon", "juice"]
BY_ID = {e.id: e for e in load_set()}


@pytest.fixture(scope="module")
def domain_lm() -> BackoffModel:
    return BackoffModel((MODEL_DIR / LM_FILE).read_text(encoding="utf-8"))


def test_an_object_is_named_by_a_noun_phrase_so_the_modal_can_is_not_the_can() -> None:
    scene = SceneWords.of(BREAKFAST)
    assert scene.mentions("can you move the milk closer to the juice".split()) == [("milk", True), ("juice", True)]
    assert scene.mentions("put the coke left of the red mug".split()) == [("coke", False), ("mug", True)]


def test_a_scene_object_is_known_by_its_catalogue_aliases_and_by_its_head_noun() -> None:
    scene = SceneWords.of(["red cup", "stapler"])
    assert {"red cup", "cup", "mug", "coffee cup", "stapler"} <= scene.present
    assert "bowl" in scene.absent and "cup" not in scene.absent


def test_the_scene_turns_whisper_s_choice_from_an_absent_object_to_a_present_one(domain_lm) -> None:
    """A deterministic n-best list: without the scene "the can" wins on whisper's score; told the table, "the cup"."""
    from voice.whisper import rerank

    nbest = [(-4.0, 10, "Put the can to the right of the plate."), (-5.0, 10, "Put the cup to the right of the plate.")]
    assert rerank(nbest, domain_lm, 0.3)[0] == "put the can to the right of the plate"  # type: ignore[index]  # not None: there are hypotheses
    told = rerank(nbest, domain_lm, 0.3, SceneWords.of(BREAKFAST), absent_penalty=2.0)
    assert told is not None and told[0] == "put the cup to the right of the plate"


def test_an_object_not_on_the_table_is_still_chosen_when_whisper_is_sure_of_it(domain_lm) -> None:
    """The penalty is fixed and small: a transcript far likelier to whisper wins though it names an absent object."""
    from voice.whisper import rerank

    nbest = [(-2.0, 10, "Put the kettle to the right of the plate."), (-9.0, 10, "Put the cup to the right of the plate.")]
    told = rerank(nbest, domain_lm, 0.3, SceneWords.of(BREAKFAST), absent_penalty=2.0)
    assert told is not None and told[0] == "put the kettle to the right of the plate"


def test_a_transcriber_that_ignores_the_scene_is_not_told_it() -> None:
    class Plain:
        name = "plain"

    tell_scene(Plain(), BREAKFAST)  # nothing happens, nothing fails
    assert not isinstance(Plain(), HearsScene)


class SceneRecorder:
    """A transcriber that hears one utterance and remembers the scene it was told before it."""

    name = "fake"

    def __init__(self) -> None:
        self.scenes: list[list[str]] = []
        self.known_when_heard: list[list[str]] = []

    def setup(self) -> None: ...

    def hear_scene(self, names) -> None:
        self.scenes.append(list(names))

    def transcribe(self, pcm: np.ndarray) -> Heard:
        self.known_when_heard.append(self.scenes[-1] if self.scenes else [])
        return Heard("what do you know", 0.9, np.asarray(pcm, np.int16))

    def utterances(self, frames):
        yield self.transcribe(np.concatenate(list(frames)))


def test_the_chat_tells_the_recogniser_the_scene_before_it_transcribes(tmp_path: Path, capsys, monkeypatch) -> None:
    from app.cli import main
    from sim.scenes import load_scene
    from voice.audio import write_wav

    fake = SceneRecorder()
    monkeypatch.setattr("voice.open_transcriber", lambda name="pocketsphinx": fake)
    monkeypatch.setattr("sys.stdin", io.StringIO(""))
    write_wav(tmp_path / "talk.wav", np.zeros(8000, np.int16))
    assert main(["chat", "--scene", "simple", "--listen", str(tmp_path / "talk.wav"), "--no-record",
                 "--memory", str(tmp_path / "m.sqlite")]) == 0
    assert "you (heard): what do you know" in capsys.readouterr().out
    assert fake.known_when_heard == [load_scene("simple").names]


# --- whisper on the recordings: skipped only when its extra is not installed ----------------------------


@pytest.mark.slow
def test_whisper_told_the_scene_hears_a_present_object_it_heard_as_an_absent_one(whisper) -> None:
    """joe at 10 dB, "place the spoon among the cup, ...": with the catalogue's prompt whisper hears "the coke"."""
    e = BY_ID["c26"]
    pcm = read_wav(e.recording("joe", "snr10"))
    whisper.hear_scene([])
    try:
        assert "coke" in whisper.transcribe(pcm).text.split()
        whisper.hear_scene(BREAKFAST)
        assert whisper.transcribe(pcm).text == normalise(e.text)
    finally:
        whisper.hear_scene([])


@pytest.mark.slow
def test_whisper_still_hears_a_clearly_said_object_that_is_not_on_the_table(whisper) -> None:
    e = BY_ID["c28"]  # "move the cup closer to the plate", clean, on a table with no cup ("cop" once the penalty is 6)
    whisper.hear_scene([o for o in BREAKFAST if o != "cup"])
    try:
        assert whisper.transcribe(read_wav(e.recording("joe", "clean"))).text == e.text
    finally:
        whisper.hear_scene([])


def test_every_object_the_spoken_set_names_is_on_the_benchmark_s_table() -> None:
    """bench_speech tells the recogniser this table; an utterance naming another object would be penalised, not lost."""
    named = {o for e in load_set() for o in (e.target, *e.references) if o}
    assert named <= set(BREAKFAST)  # BREAKFAST is bench_speech.OBJECTS and sim/scenes/breakfast.json
