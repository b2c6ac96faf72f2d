"""The rerun recorder writes a complete, readable file with everything a session review needs."""

from __future__ import annotations

from dataclasses import replace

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
from agent.core.ports import LinkPose, ModelView, PlanView, Reason
from agent.core.world import Scene, SceneObject, Task, references_aabb
from agent.dialogue.views import plan_view
from agent.model.placement import Plan
from recorder.recording import RerunRecorder, density_colors, entity_name, model_summary_markdown

from tests.dialogue.rrd import blueprint_views, columns, scalars, texts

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

    def accepts(self, task: Task, positions: np.ndarray, tolerance: float = 0.0) -> np.ndarray:
        return np.linalg.norm(np.asarray(positions) - [0.2, 0.0, 0.05], axis=1) <= 0.04 + tolerance


def a_plan() -> PlanView:
    candidates = np.array([[0.2, 0.0, 0.05], [0.25, 0.02, 0.05], [0.9, 0.0, 0.05], [0.0, 0.0, 0.05]])
    reasons = [Reason.OK, Reason.OK, Reason.OFF_TABLE, Reason.COLLISION]
    return plan_view(TASK, Plan("ok", candidates[0], candidates, np.array([-1.0, -2.0, -3.0, -4.0]), reasons, 0),
                     GaussianModel())


MODEL = ModelView("right_of", 2, (("demonstrations", "2"), ("distance from the middle of the reference object", "23.8 ± 1.7 cm"),
                                  ("angular spread", "± 0.1°")),
                  where="as taught for plate", distance_cm=23.8, height_cm=0.0, direction_deg=-11.3, angular_spread_deg=0.1)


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
    rec.log_plan(a_plan())
    rec.log_utterance("robot", "OK, I will put the cup right of the plate.")
    rec.log_model(MODEL)
    rec.log_image(np.zeros((120, 160, 3), np.uint8))
    rec.set_step(2)
    rec.log_outcome(NluError("unknown_object", "I don't know an object called 'banana'."))
    rec.log_scene(SCENE.with_pose("cup", (0.2, 0.0, 0.05)), ARM, sim_time=2.0)
    rec.close()


def test_what_was_said_is_in_the_dialogue_log(path: Path) -> None:
    record_a_turn(path)
    cols = columns(path)
    assert texts(cols, "/dialogue/person") == ["person: put the cup right of the plate"]
    assert texts(cols, "/dialogue/robot") == ["robot: OK, I will put the cup right of the plate."]
    assert {e for e in cols if e.startswith("/dialogue/")} == {"/dialogue/person", "/dialogue/robot"}


def test_state_changes_and_grounding_are_steps_apart_from_the_dialogue(path: Path) -> None:
    record_a_turn(path)
    cols = columns(path)
    assert texts(cols, "/steps/state") == ["idle -> understand (hear)"]
    nlu = [json.loads(t) for t in texts(cols, "/steps/nlu")]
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


def test_rejected_candidates_are_grey_and_feasible_ones_coloured(path: Path) -> None:
    record_a_turn(path)
    colors = [_rgb(c) for c in columns(path)["/world/plan/candidates"]["Points3D:colors"][0]]
    assert all(max(c) - min(c) <= 45 for c in colors[2:])  # off_table, collision: grey
    assert max(colors[0]) - min(colors[0]) > 100  # the densest feasible one: bright yellow


def test_each_plan_is_tallied_as_a_step(path: Path) -> None:
    record_a_turn(path)
    assert texts(columns(path), "/steps/plan") == [
        "plan cup right_of: ok; 4 candidates: 2 ok, 1 off table, 1 collision (1 of the ok ones typical)"]


def test_a_plan_made_to_answer_where_it_would_go_says_it_was_not_carried_out(path: Path) -> None:
    rec = RerunRecorder(path, config={"seed": 7, "scene": "breakfast"})
    rec.set_step(1)
    rec.log_plan(replace(a_plan(), hypothetical=True))
    rec.close()
    assert texts(columns(path), "/steps/plan") == [
        "plan cup right_of (asked where it would go: said, not done): ok; 4 candidates: 2 ok, 1 off table, 1 collision "
        "(1 of the ok ones typical)"]


def test_a_feasible_candidate_the_model_does_not_accept_is_labelled_untypical(path: Path) -> None:
    """The recording's verdict is the model's own test (PlacementModel.accepts), the one it places and answers by."""
    record_a_turn(path)
    labels = columns(path)["/world/plan/candidates"]["Points3D:labels"][0]
    assert labels[0].startswith("ok, log p") and labels[1].startswith("ok but untypical, log p")


def test_the_plans_label_rides_on_a_pin_above_the_target(path: Path) -> None:
    record_a_turn(path)
    cols = columns(path)
    pin = cols["/world/plan/pin"]
    assert pin["Arrows3D:labels"][0] == ["plan: cup right of plate"]
    assert pin["Arrows3D:origins"][0][0][2] - 0.05 >= 0.3  # far above the cup's own label at its centre
    assert "Boxes3D:labels" not in cols["/world/plan/references"]  # the references are labelled by themselves


def test_the_model_is_plotted_in_centimetres_and_degrees_as_given(path: Path) -> None:
    record_a_turn(path)
    cols = columns(path)
    assert scalars(cols, "/model/right_of/cm/radius") == [23.8]
    assert scalars(cols, "/model/right_of/cm/height") == [0.0]
    assert scalars(cols, "/model/right_of/deg/direction") == [-11.3]
    assert scalars(cols, "/model/right_of/deg/angular_spread") == [0.1]
    assert scalars(cols, "/model/right_of/demonstrations") == [2.0]


def test_the_model_panel_is_the_rows_it_was_given(path: Path) -> None:
    record_a_turn(path)
    summary = columns(path)["/model/right_of/summary"]["TextDocument:text"][0][0]
    assert summary == model_summary_markdown(MODEL)
    assert "as taught for plate" in summary and "| distance from the middle of the reference object | 23.8 ± 1.7 cm |" in summary


def test_no_raw_parameter_reaches_the_model_plots(path: Path) -> None:
    record_a_turn(path)
    model = {e for e in columns(path) if e.startswith("/model/")}
    assert not any(e.endswith(("/kappa", "/n", "/r_mean")) for e in model)


def test_a_model_known_before_any_plan_gets_its_panel_at_once(path: Path) -> None:
    rec = RerunRecorder(path)
    rec.log_model(MODEL)  # a session opened on a memory that already knows right_of
    rec.close()
    assert ("TextDocument", "/model/right_of/summary") in blueprint_views(path)
    assert ("TextDocument", "/model") not in blueprint_views(path)  # not "Model (nothing learned yet)"


def test_a_forgotten_model_is_shown_with_its_count_and_no_numbers(path: Path) -> None:
    rec = RerunRecorder(path)
    rec.log_model(ModelView("right_of", 0, (("demonstrations", "0"),)))
    rec.close()
    cols = columns(path)
    assert scalars(cols, "/model/right_of/demonstrations") == [0.0]
    assert scalars(cols, "/model/right_of/cm/radius") == [] and scalars(cols, "/model/right_of/deg/direction") == []


def test_a_plan_without_candidates_clears_the_drawing(path: Path) -> None:
    rec = RerunRecorder(path)
    empty = np.zeros((0, 3))
    lo, hi = references_aabb(SCENE, ("plate",))
    rec.log_plan(PlanView("cup", "right_of", ("plate",), "no_model", empty, np.zeros(0), (), None, (lo, hi), empty, np.zeros(0)))
    rec.close()
    assert texts(columns(path), "/steps/plan") == ["plan cup right_of: no_model, no candidates"]


def test_a_relation_gets_its_own_model_panel_when_it_is_first_learned(path: Path) -> None:
    record_a_turn(path)
    views = blueprint_views(path)
    assert ("TimeSeries", "/model/right_of/cm") in views and ("TimeSeries", "/model/right_of/deg") in views
    assert ("TextDocument", "/model/right_of/summary") in views


def test_the_layout_has_scene_camera_dialogue_and_steps_views(path: Path) -> None:
    record_a_turn(path)
    views = blueprint_views(path)
    for view in [("3D", "/world"), ("2D", "/camera"), ("TextLog", "/dialogue"), ("TextLog", "/steps"),
                 ("TextDocument", "/session")]:
        assert view in views


def _rgb(cell: int) -> tuple[int, int, int]:
    """rerun stores colours as 0xRRGGBBAA integers."""
    return ((cell >> 24) & 255, (cell >> 16) & 255, (cell >> 8) & 255)


def test_config_version_and_blueprint_are_stored(path: Path) -> None:
    record_a_turn(path)
    cols = columns(path)
    doc = cols["/session/config"]["TextDocument:text"][0][0]
    assert f"spatial-teach {__version__}" in doc and '"seed": 7' in doc
    assert cols["/__properties/spatial_teach"]["version"][0] == [__version__]
    assert len(RrdReader(str(path)).blueprints()) >= 1


def test_each_dialogue_step_is_on_the_step_timeline(path: Path) -> None:
    record_a_turn(path)
    reader = RrdReader(str(path))
    steps = {int(s) for ch in reader.stream() if ch.entity_path == "/steps/nlu"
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
