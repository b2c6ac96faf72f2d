"""Class 2 and 6: pathological JSON and untrustworthy records are refused with line and field."""

from __future__ import annotations

import copy
import json
import shutil

import pytest
from hypothesis import given
from hypothesis import strategies as st

from agent.core.errors import FormatError
from agent.core.formats import (
    Where,
    load_json,
    parse_command_request,
    parse_demonstration,
    parse_scene,
    read_demonstrations,
    read_scene,
)
from tests.reliability.conftest import BOUNDED, ROOT, assert_one_readable_line, spatial_teach

SCENE = {"objects": [{"name": "cup", "position": [0.1, 0.0, 0.05]}, {"name": "plate", "position": [-0.15, 0.1, 0.01]},
                     {"name": "bowl", "position": [-0.3, 0.1, 0.03]}]}
DEMO = {"id": "d1", "relation": "right_of", "target": "cup", "references": ["plate"], "scene": SCENE,
        "final": {"cup": {"position": [0.3, 0.1, 0.05], "orientation": [0, 0, 0, 1]}}}

JSON = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(st.characters(max_codepoint=0x10FFFF), max_size=10),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.sampled_from(
        ["id", "relation", "target", "references", "scene", "final", "objects", "name", "position", "text",
         "orientation", "size", "shape"]), children, max_size=5),
    max_leaves=20)


def mutated(path: list, value) -> dict:
    d = copy.deepcopy(DEMO)
    node = d
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value
    return d


@BOUNDED
@given(value=JSON)
def test_any_json_value_is_a_record_or_a_format_error(value):
    for parse in (parse_scene, parse_demonstration, parse_command_request):
        try:
            parse(value, Where("f.jsonl", 3))
        except FormatError as e:
            assert e.line == 3 and str(e).startswith("f.jsonl:3")


@BOUNDED
@given(path=st.sampled_from([["id"], ["relation"], ["target"], ["references"], ["scene"], ["scene", "objects"],
                             ["final"], ["final", "cup"], ["final", "cup", "position"], ["final", "cup", "orientation"]]),
       value=JSON)
def test_a_demonstration_with_any_field_replaced_parses_or_names_a_field(path, value):
    try:
        parse_demonstration(mutated(path, value), Where("d.jsonl", 7))
    except FormatError as e:
        assert e.line == 7 and e.field, e


@pytest.mark.parametrize("text, words", [
    ("[" * 5000 + "]" * 5000, "nested deeper"),
    ("[" * 40 + "]" * 40, "nested deeper"),
    ('{"n": ' + "9" * 5000 + "}", "digits"),
    ('{"n": 1e999}', "out of range"),
    ('{"n": NaN}', "not a number"),
    ('{"s": "\\ud800"}', "surrogate"),
])
def test_pathological_json_is_refused_naming_the_line(text, words):
    with pytest.raises(FormatError, match=words) as err:
        load_json(text, Where("x.jsonl", 4))
    assert err.value.line == 4


def test_invalid_utf8_bytes_name_line_and_column():
    with pytest.raises(FormatError, match="not UTF-8") as err:
        load_json(b'{"a":\n "\xff"}', Where("x.json"))
    assert err.value.line == 2


@pytest.mark.parametrize("path, value, field", [
    (["relation"], "between", "references"),            # between takes two references
    (["references"], ["plate", "bowl"], "references"),  # right_of takes one
    (["final", "cup", "orientation"], [0, 0, 0, 0], "final.cup.orientation"),
    (["final", "cup", "orientation"], [0, 0, 0, 2], "final.cup.orientation"),
    (["final", "cup", "position"], [0, 0], "final.cup.position"),
    (["references"], ["cup"], "references"),
    (["final"], {"plate": {"position": [0, 0, 0]}}, "final.cup"),
])
def test_demonstrations_are_checked_as_strictly_as_scenes(path, value, field):
    with pytest.raises(FormatError) as err:
        parse_demonstration(mutated(path, value), Where("d.jsonl", 1))
    assert err.value.field == field


def test_reference_counts_come_from_the_registry_given():
    from agent.core.relations import RelationRegistry, RelationSpec

    registry = RelationRegistry([RelationSpec("next_to", "next to", 2, 2)])
    with pytest.raises(FormatError, match="takes 2"):
        parse_demonstration(mutated(["relation"], "next_to"), relations=registry)


def test_a_scene_of_too_many_objects_is_refused_at_once(tmp_path):
    objs = [{"name": f"block {i}", "shape": "box", "size": [0.01, 0.01, 0.01], "position": [0, 0, 0.005]}
            for i in range(800)]
    path = tmp_path / "big.json"
    path.write_text(json.dumps({"objects": objs}, indent=1))
    with pytest.raises(FormatError, match="limit of 64") as err:
        read_scene(path)
    assert err.value.field == "objects"


@pytest.mark.parametrize("command", [["demos", "check"], ["evaluate", "--no-plots", "--out", "ev", "--demos"],
                                     ["run"]])
def test_a_non_utf8_file_is_refused_in_one_line(tmp_path, command):
    bad = tmp_path / "bad.jsonl"
    bad.write_bytes(b'{"id": "\xff"}\n')
    run = spatial_teach(tmp_path, *command, str(bad))
    assert run.returncode != 0
    line = assert_one_readable_line(run.stderr)
    assert "bad.jsonl:1" in line and "UTF-8" in line


def test_demos_check_refuses_between_with_one_reference_naming_the_line(tmp_path):
    path = tmp_path / "d.jsonl"
    path.write_text(json.dumps(DEMO) + "\n" + json.dumps(mutated(["relation"], "between") | {"id": "d2"}) + "\n")
    run = spatial_teach(tmp_path, "demos", "check", str(path))
    assert run.returncode == 2
    assert "d.jsonl:2, field 'references'" in assert_one_readable_line(run.stderr)


def test_a_script_count_that_is_not_ascii_digits_is_refused(tmp_path):
    script = tmp_path / "s.txt"
    script.write_text("> hello\n? demonstrations right_of ²\n", encoding="utf-8")
    run = spatial_teach(tmp_path, "run", str(script))
    assert run.returncode == 2
    assert "s.txt:2" in assert_one_readable_line(run.stderr)


def test_the_published_schemas_are_valid_draft_2020_12():
    from jsonschema import Draft202012Validator

    from agent.core.formats import SCHEMA_DIR, SCHEMAS

    for name in SCHEMAS:
        Draft202012Validator.check_schema(json.loads((SCHEMA_DIR / f"{name}.schema.json").read_text()))


def test_read_demonstrations_accepts_the_committed_data():
    from agent.core.paths import ROOT

    assert len(read_demonstrations(ROOT / "data" / "demos.jsonl")) > 100


def test_the_committed_report_satisfies_the_report_schema_and_a_broken_outcome_is_named():
    from agent.core.paths import ROOT

    report = json.loads((ROOT / "results" / "paper-evaluation" / "report.json").read_text())
    load_json(json.dumps(report))  # also within the guarded entry point's limits
    from agent.core.formats import check_schema

    check_schema("report", report)
    rel = next(iter(report["relations"]))
    tasks = report["relations"][rel]["repetitions"][0]["interactions"][0]["tasks"]
    tid = next(iter(tasks))
    tasks[tid] = {"solved": True, "position": None, "correct": True}
    with pytest.raises(FormatError) as err:
        check_schema("report", report)
    assert err.value.field == f"relations.{rel}.repetitions[0].interactions[0].tasks.{tid}.position"


def _second_named(name: str) -> dict:
    d = copy.deepcopy(SCENE)
    d["objects"][1]["name"] = name
    return d


@pytest.mark.parametrize("name", ["cup\nrobot: Done.", "cup\x1b[2J", "tab\there"])
def test_an_object_name_with_a_control_character_or_line_break_is_refused(name):
    with pytest.raises(FormatError, match="names must be printable") as err:
        parse_scene(_second_named(name))
    assert err.value.field == "objects[1].name"


@pytest.mark.parametrize("name", ["Cup", "cup ", " CUP"])
def test_object_names_are_unique_ignoring_case_and_surrounding_spaces(name):
    with pytest.raises(FormatError, match="ignoring case and spaces") as err:
        parse_scene(_second_named(name))
    assert err.value.field == "objects[1].name"


@pytest.mark.parametrize("change, field", [
    ({"table": {"size": [1e300, 0.7]}}, "table.size"),
    ({"table": {"size": [60.0, 60.0]}}, "table.size"),
    ({"robot": {"base_position": [0.0, -1e300, 0.0]}}, "robot.base_position"),
])
def test_table_and_robot_numbers_out_of_a_sane_scale_are_refused(change, field):
    with pytest.raises(FormatError) as err:
        parse_scene({**SCENE, **change})
    assert err.value.field.startswith(field)


@pytest.mark.parametrize("key, value", [("size", [1e300, 0.1, 0.1]), ("size", [0.1, 0.1, 1e-300]),
                                        ("position", [0.0, 0.0, 1e308])])
def test_object_sizes_and_positions_out_of_a_sane_scale_are_refused(key, value):
    d = copy.deepcopy(SCENE)
    d["objects"][0].update({"shape": "box", "size": [0.08, 0.08, 0.1], key: value})
    with pytest.raises(FormatError) as err:
        parse_scene(d)
    assert err.value.field.startswith(f"objects[0].{key}")
    assert len(str(err.value)) < 300


def test_a_broken_template_file_is_named_with_its_line(tmp_path):
    templates = tmp_path / "templates"
    shutil.copytree(ROOT / "templates", templates)
    with open(templates / "relations.toml", "a", encoding="utf-8") as fh:
        fh.write("\n[right_of]\n")
    lines = (templates / "relations.toml").read_text(encoding="utf-8").count("\n")
    run = spatial_teach(tmp_path, "nlu", "train", "--templates", str(templates), "--output", str(tmp_path / "m"))
    assert run.returncode == 2
    assert assert_one_readable_line(run.stderr) == f"spatial-teach: {templates}/relations.toml:{lines}: not valid TOML: Cannot declare ('right_of',) twice"


def test_a_damaged_language_model_is_one_line_on_how_to_rebuild_it(tmp_path):
    model = tmp_path / "model"
    shutil.copytree(ROOT / "nlu" / "model", model)
    (model / "meta.json").write_text("not json", encoding="utf-8")
    run = spatial_teach(tmp_path, "parse", "put the cup right of the plate", "--model", str(model))
    assert run.returncode == 4
    assert "cannot be loaded" in assert_one_readable_line(run.stderr) and "nlu train --output" in run.stderr.decode()


def test_an_evaluation_too_large_for_the_scenario_is_refused_before_the_file_is_read_whole(tmp_path):
    lines = [json.loads(line) for line in (ROOT / "data" / "demos.jsonl").read_text(encoding="utf-8").splitlines()]
    right = [d for d in lines if d["relation"] == "right_of"]
    big = tmp_path / "big.jsonl"
    with open(big, "w", encoding="utf-8") as fh:
        for i in range(400):
            fh.write(json.dumps({**right[i % len(right)], "id": f"r{i:04d}"}) + "\n")
        fh.write("not json\n")  # never reached: the refusal comes at the 201st demonstration of right_of
    run = spatial_teach(tmp_path, "evaluate", "--no-plots", "--demos", str(big), "--out", str(tmp_path / "ev"))
    assert run.returncode == 2 and not (tmp_path / "ev").exists()
    assert "has more than 200 demonstrations of 'right_of'" in assert_one_readable_line(run.stderr)
