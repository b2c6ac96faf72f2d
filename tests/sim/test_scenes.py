"""Named scenes, scene validation (line and field), and the seeded cluttered-table generator."""

import json

import numpy as np
import pytest

from agent.core.errors import FormatError
from agent.core.formats import dump_scene, parse_scene, write_scene
from sim import SCENE_NAMES, load_scene, random_scene
from sim import geometry


def test_named_scenes_include_a_breakfast_table_and_a_cluttered_one():
    assert {"breakfast", "cluttered"} <= set(SCENE_NAMES)


@pytest.mark.parametrize("name", SCENE_NAMES)
def test_named_scene_round_trips_through_a_file(name, tmp_path):
    scene = load_scene(name)
    write_scene(tmp_path / "s.json", scene)
    assert load_scene(tmp_path / "s.json") == scene


def _scene_file(tmp_path, objects):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({"objects": objects}, indent=2))
    return path


def test_object_off_the_table_is_rejected_with_its_line_and_field(tmp_path):
    path = _scene_file(tmp_path, [{"name": "cup", "position": [0.0, 0.0, 0.05]}, {"name": "milk", "position": [0.7, 0.0, 0.1]}])
    with pytest.raises(FormatError) as err:
        load_scene(path)
    assert err.value.field == "objects[1].position"
    assert err.value.line == path.read_text().splitlines().index('      "name": "milk",') + 1


def test_overlapping_objects_are_rejected(tmp_path):
    path = _scene_file(tmp_path, [{"name": "cup", "position": [0.0, 0.0, 0.05]}, {"name": "glass", "position": [0.05, 0.0, 0.06]}])
    with pytest.raises(FormatError, match="overlaps 'glass'") as err:
        load_scene(path)
    assert err.value.field == "objects[0].position"


def test_object_sunk_into_the_table_is_rejected(tmp_path):
    path = _scene_file(tmp_path, [{"name": "cup", "position": [0.0, 0.0, 0.0]}])
    with pytest.raises(FormatError, match="below the table"):
        load_scene(path)


def test_stacked_objects_touching_are_accepted(tmp_path):
    path = _scene_file(tmp_path, [{"name": "plate", "position": [0.0, 0.0, 0.01]}, {"name": "cup", "position": [0.0, 0.0, 0.07]}])
    assert len(load_scene(path)) == 2


def test_malformed_json_names_the_line(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{\n  "objects": [\n    {"name": "cup",, }\n  ]\n}\n')
    with pytest.raises(FormatError) as err:
        load_scene(path)
    assert err.value.line == 3


def test_a_directory_is_not_a_scene_file(tmp_path):
    with pytest.raises(FormatError, match="cannot read"):
        load_scene(tmp_path)


def test_unknown_scene_name_is_a_format_error():
    with pytest.raises(FormatError, match="named scene"):
        load_scene("no-such-scene")


def test_object_the_catalogue_lacks_is_first_class(tmp_path):
    path = _scene_file(tmp_path, [{"name": "teapot", "shape": "sphere", "size": [0.15, 0.15, 0.15], "position": [0.1, 0.0, 0.075]}])
    assert load_scene(path).get("teapot").shape == "sphere"


def test_random_scene_is_determined_by_the_seed():
    assert random_scene(np.random.default_rng(3)) == random_scene(np.random.default_rng(3))
    assert random_scene(np.random.default_rng(3)) != random_scene(np.random.default_rng(4))


@pytest.mark.parametrize("seed", range(12))
def test_random_scene_is_a_valid_cluttered_table(seed):
    scene = random_scene(np.random.default_rng(seed))
    assert 4 <= len(scene) <= 10
    assert any(not o.active for o in scene) and sum(o.active for o in scene) >= 2
    for i, a in enumerate(scene.objects):
        assert geometry.is_upright(a)
        assert abs(a.position[2] - a.size[2] / 2) < 1e-9
        for b in scene.objects[i + 1 :]:
            assert geometry.footprint_distance(a, b) >= 0.03
    assert parse_scene(dump_scene(scene)) == scene


@pytest.mark.parametrize("n_objects", [(2, 4), (8, 5), (25, 30)])
def test_an_impossible_object_count_is_refused_instead_of_looping(n_objects):
    with pytest.raises(ValueError, match="n_objects"):
        random_scene(np.random.default_rng(0), n_objects)
