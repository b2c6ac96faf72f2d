"""The rerun recorder writes a complete, readable file with everything a session review needs."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from agent import __version__
from agent.core.outcomes import GroundedCommand, NluError
from agent.model.placement import Plan
from agent.core.ports import LinkPose, Reason
from agent.recording import RerunRecorder, density_colors, entity_name
from agent.core.world import Scene, SceneObject, Task
from tests.dialogue.rrd import columns, scalars, texts

SCENE = Scene((
    SceneObject("plate", "cylinder", (0.24, 0.24, 0.02), (0.0, 0.0, 0.01), color=(0.9, 0.9, 0.9)),
    SceneObject("cup", "cylinder", (0.08, 0.08, 0.10), (-0.3, 0.2, 0.05), color=(0.8, 0.2, 0.2)),
    SceneObject("cereal box", "box", (0.19, 0.07, 0.26), (0.3, 0.2, 0.13)),
    SceneObject("apple", "sphere", (0.075, 0.075, 0.075), (0.3, -0.2, 0.0375)),
))
TASK = Task(SCENE, "right_of", "cup", ("plate",))
ARM = [LinkPose("panda_link0", (0.0, -0.45, 0.0), (0, 0, 0, 1)), LinkPose("panda_link1", (0.0, -0.45, 0.33), (0, 0, 0, 1))]


class GaussianModel:
    """A stand-in PlacementModel (the recorder only draws it)."""

    def propose(self, task: Task, n: int, rng: np.random.Generator) -> np.ndarray:
        return np.array([0.2, 0.0, 0.05]) + rng.normal(0.0, 0.03, (n, 3))

    def log_density(self, task: Task, positions: np.ndarray) -> np.ndarray:
        return -np.sum((positions - [0.2, 0.0, 0.05]) ** 2, axis=1)


def a_plan() -> Plan:
    candidates = np.array([[0.2, 0.0, 0.05], [0.25, 0.02, 0.05], [0.9, 0.0, 0.05], [0.0, 0.0, 0.05]])
    reasons = [Reason.OK, Reason.OK, Reason.OFF_TABLE, Reason.COLLISION]
    return Plan("ok", candidates[0], candidates, np.array([-1.0, -2.0, -3.0, -4.0]), reasons, 0)


@pytest.fixture
def strict():
    rr.set_strict_mode(True)
    yield
    rr.set_strict_mode(False)


@pytest.fixture
def path(tmp_path: Path, strict: None) -> Path:
    return tmp_path / "session.rrd"


def record_a_turn(path: Path) -> None:
    rec = RerunRecorder(path, config={"seed": 7, "scene": "breakfast"})
    rec.set_step(1)
    rec.log_utterance("person", "put the cup right of the plate")
    rec.log_state("idle", "understand", "hear")
    rec.log_outcome(GroundedCommand("cup", "right_of", ("plate",)))
    rec.log_scene(SCENE, ARM, sim_time=0.5)
    rec.log_plan(TASK, a_plan(), GaussianModel())
    rec.log_utterance("robot", "OK, I will put the cup right of the plate.")
    rec.log_model("right_of", {"n": 3.0, "kappa": 1e6, "r_mean": 1.4, "r_std": 0.1})
    rec.log_image(np.zeros((120, 160, 3), np.uint8))
    rec.set_step(2)
    rec.log_outcome(NluError("unknown_object", "I don't know an object called 'banana'."))
    rec.log_scene(SCENE.with_pose("cup", (0.2, 0.0, 0.05)), ARM, sim_time=2.0)
    rec.close()


def test_states_utterances_and_grounding_are_logged(path: Path) -> None:
    record_a_turn(path)
    cols = columns(path)
    assert texts(cols, "/dialogue/state") == ["idle -> understand (hear)"]
    assert texts(cols, "/dialogue/person") == ["person: put the cup right of the plate"]
    assert texts(cols, "/dialogue/robot") == ["robot: OK, I will put the cup right of the plate."]
    nlu = [json.loads(t) for t in texts(cols, "/dialogue/nlu")]
    assert nlu[0] == {"kind": "command", "target": "cup", "relation": "right_of", "references": ["plate"]}
    assert nlu[1]["error"] == "unknown_object"


def test_every_object_is_logged_with_its_shape_and_name(path: Path) -> None:
    record_a_turn(path)
    cols = columns(path)
    assert cols["/world/objects/cup"]["Cylinders3D:labels"][0] == ["cup"]
    assert cols["/world/objects/cereal_box"]["Boxes3D:labels"][0] == ["cereal box"]
    assert cols["/world/objects/apple"]["Ellipsoids3D:labels"][0] == ["apple"]
    assert "Boxes3D:half_sizes" in cols["/world/table"]
    assert cols["/world/arm/links"]["Boxes3D:labels"][0] == ["panda_link0", "panda_link1"]


def test_only_objects_that_moved_are_logged_again(path: Path) -> None:
    record_a_turn(path)
    cols = columns(path)
    cups = cols["/world/objects/cup"]["Cylinders3D:centers"]
    assert len(cups) == 2 and cups[1][0] == pytest.approx([0.2, 0.0, 0.05])
    assert len(cols["/world/objects/plate"]["Cylinders3D:centers"]) == 1


def test_candidates_carry_their_verdicts_and_the_chosen_position(path: Path) -> None:
    record_a_turn(path)
    cols = columns(path)
    labels = cols["/world/plan/candidates"]["Points3D:labels"][0]
    assert labels[2:] == ["off_table", "collision"] and labels[0].startswith("ok")
    assert cols["/world/plan/chosen"]["Points3D:positions"][0][0] == pytest.approx([0.2, 0.0, 0.05])
    assert len(cols["/world/plan/distribution"]["Points3D:positions"][0]) == 300


def test_model_parameters_are_time_series(path: Path) -> None:
    record_a_turn(path)
    cols = columns(path)
    assert scalars(cols, "/model/right_of/n") == [3.0]
    assert scalars(cols, "/model/right_of/kappa") == [1e6]


def test_config_version_and_blueprint_are_stored(path: Path) -> None:
    record_a_turn(path)
    cols = columns(path)
    doc = cols["/session/config"]["TextDocument:text"][0][0]
    assert f"spatial-teach {__version__}" in doc and '"seed": 7' in doc
    assert cols["/__properties/spatial_teach"]["version"][0] == [__version__]
    assert len(RrdReader(str(path)).blueprints()) == 1


def test_each_dialogue_step_is_on_the_step_timeline(path: Path) -> None:
    record_a_turn(path)
    reader = RrdReader(str(path))
    steps = {int(s) for ch in reader.stream() if ch.entity_path == "/dialogue/nlu"
             for s in ch.to_record_batch().column("step").to_pylist()}
    assert steps == {1, 2}


def test_rerun_rrd_verify_accepts_the_file(path: Path) -> None:
    record_a_turn(path)
    exe = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
    assert exe is not None
    done = subprocess.run([exe, "rrd", "verify", str(path)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr


def test_density_colours_run_from_dark_to_bright() -> None:
    c = density_colors(np.array([-5.0, -1.0, 0.0, np.nan]))
    assert c[0].sum() < c[1].sum() < c[2].sum()
    assert c[3].tolist() == c[0].tolist()  # no density: drawn as the lowest


def test_object_names_become_safe_entity_paths() -> None:
    assert entity_name("cereal box") == "cereal_box"
    assert entity_name("tea/milk") == "tea_milk"
