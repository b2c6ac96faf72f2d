"""The formats.md readers: round-trips, catalogue defaults, and errors that name line and field."""

import json

import pytest

from agent.core.errors import FormatError
from agent.core.formats import (
    dump_demonstration,
    dump_scene,
    parse_scene,
    read_demonstrations,
    read_scene,
    write_demonstrations,
)
from agent.core.world import Demonstration

SCENE = {
    "table": {"size": [1.0, 0.7]},
    "robot": {"base_position": [0.0, -0.45, 0.0]},
    "objects": [
        {"name": "cup", "shape": "cylinder", "size": [0.08, 0.08, 0.10], "position": [0.10, 0.05, 0.05],
         "orientation": [0, 0, 0, 1], "color": [0.8, 0.2, 0.2]},
        {"name": "plate", "shape": "cylinder", "size": [0.24, 0.24, 0.02], "position": [-0.15, 0.10, 0.01]},
    ],
}


def test_scene_round_trips_through_its_dict():
    scene = parse_scene(SCENE)
    assert parse_scene(dump_scene(scene)) == scene


def test_catalogue_object_may_omit_shape_size_and_colour():
    scene = parse_scene({"objects": [{"name": "milk", "position": [0, 0, 0.1]}]})
    assert scene.get("milk").shape == "box" and scene.get("milk").size == (0.07, 0.07, 0.20)


def test_unknown_object_without_geometry_is_rejected_naming_the_field():
    with pytest.raises(FormatError, match=r"objects\[0\]\.shape"):
        parse_scene({"objects": [{"name": "teapot", "position": [0, 0, 0]}]})


def test_scene_file_error_names_the_line(tmp_path):
    path = tmp_path / "s.json"
    path.write_text(json.dumps(SCENE, indent=2).replace('"size": [\n        0.24', '"size": [\n        -0.24'))
    with pytest.raises(FormatError) as err:
        read_scene(path)
    assert err.value.field == "objects[1].size" and err.value.line is not None


def test_demonstration_file_error_names_line_and_field(tmp_path):
    demo = {"id": "d1", "relation": "right_of", "target": "cup", "references": ["plate"], "scene": SCENE,
            "final": {"cup": {"position": [0.3, 0.1, 0.05]}}}
    bad = dict(demo, id="d2", references=["cup"])
    path = tmp_path / "d.jsonl"
    path.write_text(json.dumps(demo) + "\n" + json.dumps(bad) + "\n")
    with pytest.raises(FormatError) as err:
        read_demonstrations(path)
    assert (err.value.line, err.value.field) == (2, "references")


def test_demonstrations_round_trip_through_jsonl(tmp_path):
    scene = parse_scene(SCENE)
    demo = Demonstration("d1", "right_of", "cup", ("plate",), scene, {"cup": ((0.3, 0.1, 0.05), (0, 0, 0, 1))}, "Put it.")
    path = tmp_path / "d.jsonl"
    write_demonstrations(path, [demo])
    (back,) = read_demonstrations(path)
    assert dump_demonstration(back) == dump_demonstration(demo)
