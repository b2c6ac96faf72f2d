"""A real session's recording holds states, utterances, scene, candidates and model parameters."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import rerun as rr

from app.script import read_script, run_script
from app.compose import SessionDriver
from app.session import SessionOptions
from tests.dialogue.conftest import SCRIPTS
from tests.dialogue.rrd import columns, scalars, texts


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory, understander) -> dict:
    tmp = tmp_path_factory.mktemp("recorded")
    path = tmp / "session.rrd"
    rr.set_strict_mode(True)
    try:
        driver = SessionDriver(SessionOptions(scene=str(SCRIPTS / "scene.json"), memory=str(tmp / "m.sqlite"),
                                              record=str(path)), understander=understander)
        try:
            result = run_script(read_script(SCRIPTS / "03_execute.txt"), driver)
        finally:
            driver.close()
    finally:
        rr.set_strict_mode(False)
    assert result.ok, result.failure
    return {"path": path, "cols": columns(path)}


def test_every_state_change_is_recorded(recording: dict) -> None:
    states = texts(recording["cols"], "/steps/state")
    assert "plan -> query (planned)" in states and "plan -> execute (planned)" in states
    assert "update -> thank (learned)" in states and states[-1] == "execute -> done (executed)"


def test_every_utterance_and_grounding_is_recorded(recording: dict) -> None:
    cols = recording["cols"]
    assert texts(cols, "/dialogue/person")[0] == "person: put the cup to the right of the plate"
    assert "robot: Done." in texts(cols, "/dialogue/robot")
    assert texts(cols, "/dialogue/world")[0] == "world: (the person moves the cup to x=0.250 y=0.000)"
    grounded = [json.loads(t) for t in texts(cols, "/steps/nlu")]
    assert {"kind": "command", "target": "cup", "relation": "right_of", "references": ["plate"]} in grounded
    assert {"kind": "cue", "correction": False} in grounded


def test_the_scene_objects_and_the_moving_arm_are_recorded(recording: dict) -> None:
    cols = recording["cols"]
    for name in ("plate", "cup", "milk", "bowl", "spoon"):
        assert f"/world/objects/{name}" in cols
    cup = cols["/world/objects/cup"]["Cylinders3D:centers"]
    assert len(cup) > 5  # it moved: by hand twice, then step by step in the gripper
    assert cup[-1][0] == pytest.approx([0.25, 0.0, 0.05], abs=0.02)
    assert len(cols["/world/arm/links"]["Boxes3D:centers"]) > 10



def test_a_camera_image_is_recorded_at_every_dialogue_step(recording: dict) -> None:
    steps = [s for s in read_script(SCRIPTS / "03_execute.txt").steps if s.kind != "expect"]
    images = recording["cols"]["/camera/image"]["EncodedImage:media_type"]
    assert len(images) == len(steps) + 1 and images[0] == ["image/jpeg"]  # + the scene at the start


def test_the_plans_candidates_are_recorded_with_their_verdicts(recording: dict) -> None:
    cols = recording["cols"]
    (candidates,) = cols["/world/plan/candidates"]["Points3D:positions"]
    (labels,) = cols["/world/plan/candidates"]["Points3D:labels"]
    assert len(candidates) == len(labels) == 50
    assert any(label.startswith("ok") for label in labels)
    assert "/world/plan/chosen" in cols and "/world/plan/distribution" in cols


def test_the_model_is_recorded_in_centimetres_and_degrees_after_the_update(recording: dict) -> None:
    cols = recording["cols"]
    assert scalars(cols, "/model/right_of/demonstrations") == [1.0]
    # The person put the cup at (0.25, 0), right of the plate at (0, 0.05): 25.5 cm at -11.3 degrees.
    assert scalars(cols, "/model/right_of/cm/radius") == [pytest.approx(25.5, abs=0.5)]
    assert scalars(cols, "/model/right_of/deg/direction") == [pytest.approx(-11.3, abs=1.0)]
    assert scalars(cols, "/model/right_of/deg/angular_spread")[0] < 5.0  # one demonstration: sharply peaked
    assert "| demonstrations | 1 |" in cols["/model/right_of/summary"]["TextDocument:text"][0][0]


def test_rerun_verifies_the_recording(recording: dict) -> None:
    exe = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
    assert exe is not None
    done = subprocess.run([exe, "rrd", "verify", str(recording["path"])], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
