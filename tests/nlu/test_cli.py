"""`spatial-teach parse` and `spatial-teach nlu`, run in process."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from app.cli import main

TINY = ["--n-train", "60", "--n-dev", "20", "--max-steps", "4"]


def test_parse_prints_the_grounded_command_as_json(capsys):
    assert main(["parse", "Put the tea to the right of the cup", "--objects", "tea,cup,milk"]) == 0
    assert json.loads(capsys.readouterr().out) == \
        {"kind": "command", "target": "tea", "relation": "right_of", "references": ["cup"]}


def test_parse_jsonl_writes_one_line_per_input_line_in_order(tmp_path: Path, capsys):
    requests = [
        {"id": "c1", "text": "Put the tea to the right of the cup", "objects": ["tea", "cup", "milk"]},
        {"id": "c2", "text": "no, put it here", "objects": ["tea", "cup", "milk"]},
        {"id": "c3", "text": "put the banana behind the cup", "objects": ["tea", "cup", "milk"]},
        {"id": "c4", "text": "now put it behind the milk", "objects": ["tea", "cup", "milk"], "context_target": "cup"},
    ]
    path = tmp_path / "in.jsonl"
    path.write_text("\n".join(json.dumps(r) for r in requests) + "\n", encoding="utf-8")
    assert main(["parse", "--jsonl", str(path)]) == 0
    out = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [o["id"] for o in out] == ["c1", "c2", "c3", "c4"]
    assert out[0] == {"id": "c1", "kind": "command", "target": "tea", "relation": "right_of", "references": ["cup"]}
    assert out[1] == {"id": "c2", "kind": "cue", "correction": True}
    assert out[2]["kind"] == "error" and out[2]["error"] == "unknown_object" and "banana" in out[2]["message"]
    assert out[3] == {"id": "c4", "kind": "command", "target": "cup", "relation": "behind", "references": ["milk"]}


def test_parse_jsonl_names_the_line_and_field_of_a_malformed_request(tmp_path: Path, capsys):
    path = tmp_path / "in.jsonl"
    path.write_text('{"id": "c1", "text": "put it here", "objects": []}\n{"id": "c2", "text": 3, "objects": []}\n')
    assert main(["parse", "--jsonl", str(path)]) == 2
    captured = capsys.readouterr()
    first, second = (json.loads(line) for line in captured.out.splitlines())  # the batch goes on (issue 11)
    assert first["kind"] == "cue" and second["id"] == "c2" and second["kind"] == "error"
    assert "in.jsonl:2, field 'text'" in second["message"] and "1 malformed line" in captured.err


def test_nlu_info_reports_the_shipped_model_up_to_date(capsys):
    assert main(["nlu", "info"]) == 0
    assert "up to date" in capsys.readouterr().out


def test_nlu_train_builds_a_loadable_model_and_records_its_templates(tmp_path: Path, capsys):
    from nlu.templates import templates_hash
    from nlu.train import is_stale, read_record
    from nlu.understander import SpacyUnderstander

    out = tmp_path / "model"
    assert main(["nlu", "train", "--output", str(out), "--n-train", "80", "--n-dev", "20", "--max-steps", "5"]) == 0
    record = read_record(out)
    assert record is not None and record["templates_sha256"] == templates_hash() and record["n_train"] == 80
    assert not is_stale(out)
    assert {"spacy", "thinc", "numpy", "blis", "blis_kernel"} <= set(record["environment"])
    u = SpacyUnderstander(model_path=out)
    assert u.understand("put it here", ["cup"]).kind == "cue"  # loads; 5 steps teach it little else


def test_a_missing_model_is_reported_in_one_sentence(tmp_path: Path, capsys):
    assert main(["parse", "put it here", "--model", str(tmp_path / "nowhere")]) == 4
    assert "spatial-teach nlu train" in capsys.readouterr().err


def test_training_twice_with_one_seed_gives_identical_model_files(tmp_path: Path, capsys):
    import filecmp

    args = ["--n-train", "60", "--n-dev", "20", "--max-steps", "4", "--seed", "7"]
    for name in ("a", "b"):
        assert main(["nlu", "train", "--output", str(tmp_path / name), *args]) == 0
    files = sorted(p.relative_to(tmp_path / "a") for p in (tmp_path / "a").rglob("*") if p.is_file())
    _, mismatch, errors = filecmp.cmpfiles(tmp_path / "a", tmp_path / "b", [str(f) for f in files], shallow=False)
    assert not mismatch and not errors
    assert "spatial-teach-nlu-" not in (tmp_path / "a" / "config.cfg").read_text()  # no temporary paths kept


def test_parse_without_objects_grounds_against_every_object_of_the_catalogue(capsys):
    assert main(["parse", "put the juice box between the kettle and the bowl"]) == 0
    assert json.loads(capsys.readouterr().out) == \
        {"kind": "command", "target": "juice", "relation": "between", "references": ["kettle", "bowl"]}


def test_parse_with_objects_grounds_against_those_only(capsys):
    assert main(["parse", "put the kettle left of the cup", "--objects", "cup,plate"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["error"] == "unknown_object" and "kettle" in out["message"] and "I can see: cup, plate." in out["message"]


def test_nlu_train_writes_a_build_directory_and_leaves_the_shipped_model_alone(tmp_path: Path, monkeypatch, capsys):
    from nlu.fingerprint import model_files
    from nlu.train import DEFAULT_MODEL_DIR

    shipped = model_files(DEFAULT_MODEL_DIR)
    monkeypatch.chdir(tmp_path)
    for _ in range(2):  # the second run replaces the model the first one wrote
        assert main(["nlu", "train", *TINY]) == 0
    out = capsys.readouterr().out
    assert model_files(DEFAULT_MODEL_DIR) == shipped
    assert (tmp_path / "build" / "nlu-model" / "training.json").is_file()
    assert f"model written to {tmp_path / 'build' / 'nlu-model'}" in out
    assert "trained from other inputs (n_train 4000 -> 60" in out  # says why it is not the shipped model
    assert f"--model {tmp_path / 'build' / 'nlu-model'}" in out and "nlu train --replace" in out


def test_nlu_train_refuses_to_replace_a_folder_it_did_not_write(tmp_path: Path, capsys):
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "meta.json").write_text("{}")
    (folder / "notes.txt").write_text("keep me")
    assert main(["nlu", "train", "--output", str(folder), *TINY]) == 1
    assert "is not a folder this program wrote (notes.txt); refusing to replace it" in capsys.readouterr().err
    assert sorted(p.name for p in folder.iterdir()) == ["meta.json", "notes.txt"]


def test_nlu_train_replace_and_output_exclude_each_other(tmp_path: Path):
    with pytest.raises(SystemExit) as exit_:
        main(["nlu", "train", "--replace", "--output", str(tmp_path / "m")])
    assert exit_.value.code == 2


def test_nlu_evaluate_is_another_name_for_nlu_eval(tmp_path: Path, capsys):
    from agent.core.paths import ROOT

    data = tmp_path / "one.jsonl"
    data.write_text((ROOT / "tests" / "data" / "nlu_heldout.jsonl").read_text().splitlines()[0] + "\n")
    assert main(["nlu", "evaluate", "--data", str(data)]) == 0
    evaluate = capsys.readouterr().out
    assert main(["nlu", "eval", "--data", str(data)]) == 0
    assert evaluate == capsys.readouterr().out and "100.0%" in evaluate
