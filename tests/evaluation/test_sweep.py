"""`spatial-teach sweep`: the spec is validated field by field, cells are keyed by what their reports
depend on, a re-run skips what is done, and a failing cell is a row of the table, not the end."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from app.sweep import SpecError, cell_inputs, cell_key, parse_spec
from app.commands.sweep import Plan, execute, read_spec, rows
from app.sweep_tasks import LocalExecutor, generate_argv, generate_options

ROOT = Path(__file__).resolve().parents[2]
DEMOS = ROOT / "data" / "demos.jsonl"
UNCATALOGUED = Path(__file__).parent / "data" / "uncatalogued.jsonl"
CODE = {"version": "test", "sources": "0"}


def spec_of(**raw):
    raw.setdefault("data", [{"file": str(DEMOS)}])
    return parse_spec(raw, ROOT, generate_options())


def keys_of(spec):
    return [cell_key(cell_inputs(spec, c, "sha", CODE)) for c in spec.cells()]


def error_of(**raw) -> str:
    with pytest.raises(SpecError) as e:
        spec_of(**raw)
    return str(e.value)


# --- validation: every error names its field -------------------------------------------------------------


def test_an_unknown_field_of_a_configuration_is_named_with_its_path():
    message = error_of(configurations={"x": {"planning": {"gat": 0.9}}})
    assert message.startswith("configurations.x.planning.gat: no such field of PlanningConfig")


def test_a_value_of_the_wrong_type_is_named_with_what_was_expected():
    assert error_of(configurations={"x": {"planning.gate": "high"}}) == \
        "configurations.x.planning.gate: expected a number or \"none\", got 'high'"


def test_a_value_the_dataclass_refuses_is_named_with_the_dataclass_reason():
    message = error_of(configurations={"x": {"planning.gate": 1.5}})
    assert message.startswith("configurations.x.planning.gate: gate must be in (0, 1)")


def test_a_grid_axis_is_validated_like_an_override():
    assert error_of(grid={"prior.gap_sd": [0.02, -1]}).startswith("grid.prior.gap_sd: gap_sd must be >= 0")


def test_an_unknown_protocol_is_named_with_the_ones_the_code_has():
    assert error_of(protocols=["nonsense"]).startswith("protocols: unknown protocol 'nonsense'; this code has paper")


def test_an_unknown_generate_option_is_named_with_the_ones_demos_generate_has():
    message = error_of(data=[{"generate": {"seed": 7, "colour": "red"}}])
    assert message.startswith("data[0].generate.colour: `demos generate` has no such option (it has ")
    assert "per_relation" in message and "seed" in message


def test_a_missing_data_file_and_an_unknown_key_are_named():
    assert error_of(data=[{"file": "no/such.jsonl"}]).startswith("data[0].file: no such file")
    assert error_of(seeds=[0], colour="red").startswith("colour: unknown key")
    assert error_of(seeds=[0, "1"]).startswith("seeds: expected a non-empty list of integers")


def test_the_spec_file_s_errors_name_the_file(tmp_path):
    spec = tmp_path / "bad.toml"
    spec.write_text('learner = "nobody"\n[[data]]\nfile = "x"\n')
    from agent.core.errors import FormatError

    with pytest.raises(FormatError, match=r"bad.toml: learner: unknown learner 'nobody'"):
        read_spec(spec)


def test_none_sets_an_optional_field_and_a_subfield_of_none_starts_from_its_defaults():
    spec = spec_of(configurations={"no_gate": {"planning.gate": "none"}, "paper_searched": {"learner": "paper",
                                                                                             "planning.retries": 1}})
    no_gate, searched = spec.configurations
    assert no_gate.model.planning.gate is None
    assert searched.learner == "paper" and searched.model.planning.retries == 1 and searched.model.planning.gate == 0.995


def test_generate_options_become_the_demos_generate_command_line():
    spec = spec_of(data=[{"generate": {"seed": 7, "per-relation": 2, "relations": ["right_of"]}}])
    assert generate_argv(spec.data[0].generate) == ["--per-relation", "2", "--relations", "right_of", "--seed", "7"]


# --- keys ----------------------------------------------------------------------------------------------------


def test_keys_are_stable_and_defaults_spelled_out_change_nothing():
    assert keys_of(spec_of(configurations={"a": {}})) == keys_of(spec_of(configurations={"b": {"planning.gate": 0.995}}))
    assert keys_of(spec_of(seeds=[0, 1])) == keys_of(spec_of(seeds=[0, 1]))


def test_one_field_changes_the_key_of_exactly_the_cells_it_touches():
    before = keys_of(spec_of(configurations={"a": {}, "b": {"prior.gap_sd": 0.03}}, seeds=[0, 1]))
    after = keys_of(spec_of(configurations={"a": {}, "b": {"prior.gap_sd": 0.031}}, seeds=[0, 1]))
    assert before[:2] == after[:2] and before[2] != after[2] and before[3] != after[3]
    spec = spec_of(seeds=[0])
    cell = spec.cells()[0]
    assert cell_key(cell_inputs(spec, cell, "sha-a", CODE)) != cell_key(cell_inputs(spec, cell, "sha-b", CODE))
    assert cell_key(cell_inputs(spec, cell, "sha-a", CODE)) != cell_key(cell_inputs(spec, cell, "sha-a", CODE | {"sources": "1"}))


def test_generated_data_is_keyed_by_its_options_with_defaults_filled_in():
    a = spec_of(data=[{"generate": {}}])
    b = spec_of(data=[{"generate": {"seed": 0, "per_relation": 10}}])
    c = spec_of(data=[{"generate": {"seed": 7}}])
    assert keys_of(a) == keys_of(b) != keys_of(c)


# --- running: resume, failures -------------------------------------------------------------------------------


SMALL = """
name = "small"
relations = ["right_of"]
repetitions = 1
seeds = [0, 1]
[configurations]
default = {{}}
[[data]]
name = "seed 0"
file = "{demos}"
[[data]]
name = "uncatalogued"
file = "{other}"
"""


@pytest.fixture(scope="module")
def executor():
    ex = LocalExecutor(1)  # in this process: one world for every cell
    yield ex
    ex.close()


def test_a_rerun_skips_done_cells_and_a_deleted_cell_is_the_only_one_run_again(tmp_path, executor):
    spec_file = tmp_path / "small.toml"
    spec_file.write_text(SMALL.format(demos=DEMOS, other=UNCATALOGUED))
    out = tmp_path / "out"
    (out / "cells").mkdir(parents=True)
    plan = Plan(read_spec(spec_file), out)
    assert execute(plan, executor) == 4
    kept = out / "cells" / plan.keys[0] / "report.json"
    stamp = kept.stat().st_mtime_ns
    again = Plan(read_spec(spec_file), out)
    assert again.pending() == []
    start = time.perf_counter()
    assert execute(again, executor) == 0
    assert time.perf_counter() - start < 2.0
    (out / "cells" / plan.keys[3] / "cell.json").unlink()  # as if interrupted before that cell was written
    resumed = Plan(read_spec(spec_file), out)
    assert resumed.pending() == [3]
    assert execute(resumed, executor) == 1
    assert kept.stat().st_mtime_ns == stamp
    assert [r["status"] for r in rows(resumed)] == ["ok"] * 4


def test_a_failing_cell_is_reported_in_the_table_and_the_others_run(tmp_path, executor):
    spec_file = tmp_path / "failing.toml"
    spec_file.write_text(SMALL.format(demos=DEMOS, other=UNCATALOGUED).replace('["right_of"]', '["right_of", "left_of"]')
                         .replace("seeds = [0, 1]", "seeds = [0]"))
    out = tmp_path / "out"
    (out / "cells").mkdir(parents=True)
    plan = Plan(read_spec(spec_file), out)
    execute(plan, executor)
    ok, failed = rows(plan)
    assert ok["status"] == "ok" and ok["correct"] is not None
    assert failed["status"] == "failed" and "no demonstrations of left_of in the file" in failed["error"]
    assert Plan(read_spec(spec_file), out).pending() == [1]  # a failed cell is tried again next time


def test_the_command_writes_the_tables_and_says_which_cell_failed(tmp_path, capsys):
    from app.cli import main

    spec_file = tmp_path / "failing.toml"
    spec_file.write_text(SMALL.format(demos=DEMOS, other=UNCATALOGUED).replace('["right_of"]', '["left_of"]')
                         .replace("seeds = [0, 1]", "seeds = [0]"))
    out = tmp_path / "out"
    assert main(["sweep", str(spec_file), "--out", str(out), "--workers", "1", "--no-plots"]) == 1
    printed = capsys.readouterr().out
    assert "2 cells: 0 already done, 2 run, 1 failed" in printed
    assert "failed: default / uncatalogued / seed 0 / paper: ValueError: no demonstrations of left_of" in printed
    csv_lines = (out / "results.csv").read_text().splitlines()
    assert csv_lines[0].startswith("configuration,data,seed,protocol,status,") and len(csv_lines) == 3
    summary = (out / "summary.md").read_text()
    assert "| default | seed 0 | 0 | paper | " in summary and "| default | uncatalogued | 0 | paper | failed: " in summary
    report = json.loads(next((out / "cells").glob("*/report.json")).read_text())
    assert report["config"]["learner"] == "default" and report["config"]["model"]["planning"]["gate"] == 0.995


def test_an_option_the_parser_converts_is_checked_by_the_parser_s_own_converter():
    from app.sweep import OptionSpec

    def share(text):
        if not 0.0 <= float(text) <= 1.0:
            raise ValueError(f"a rate is between 0 and 1, got {text}")
        return float(text)

    options = {"mistakes": OptionSpec(float, 0.0, flag="--mistakes", check=share), "seed": OptionSpec(int, 0, flag="--seed")}
    with pytest.raises(SpecError, match=r"^data\[0\]\.generate\.mistakes: a rate is between 0 and 1, got 1.5$"):
        parse_spec({"data": [{"generate": {"mistakes": 1.5}}]}, ROOT, options)
    ok = parse_spec({"data": [{"generate": {"mistakes": 0.1}}, {"generate": {"mistakes": 0}}]}, ROOT, options)
    assert ok.data[0].generate == (("mistakes", 0.1),) and ok.data[1].generate == ()


def test_protocols_pass_through_to_those_the_evaluation_has():
    spec = parse_spec({"data": [{"file": str(DEMOS)}], "protocols": ["paper", "corrections"]}, ROOT, generate_options(),
                      protocols=("paper", "corrections"))
    assert [c.protocol for c in spec.cells()] == ["paper", "corrections"]
    assert len(set(keys_of(spec))) == 2
