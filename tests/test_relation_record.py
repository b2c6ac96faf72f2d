"""A relation is added by one record in templates/relations.toml plus its phrasings file, nothing else.

The test copies templates/ to a temporary directory, adds records there and teaches them end to
end through the real stack (`spatial-teach run`: spaCy NLU, pybullet world, SQLite memory), with
SPATIAL_TEACH_TEMPLATES pointing at the copy. The shipped NER was trained on the twelve relations
only; a new phrase is understood through the run-time relation ruler that the understander builds
from the records' phrasings (no retraining).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from agent.core.paths import ROOT, templates_dir

pytestmark = pytest.mark.slow

RECORDS = '''
[above]
phrase = "above"
references = [1, 1]
frame = "absolute"
stacks = true
baseline = { rule = "offset", axis = [0.0, 0.0, 1.0], distance = 0.10 }
judge = { rule = "on_top_of" }
task = { support_ratio = 0.8 }

[north_of]
phrase = "north of"
command = "to the north of"
references = [1, 1]
frame = "absolute"
baseline = { rule = "offset", axis = [0.0, 1.0, 0.0], distance = 0.20 }
judge = { rule = "directional", azimuth_deg = 90.0, direction_tolerance_deg = 45.0, max_gap = 0.20 }
'''
"""Two new relations reusing rules by name: "above" stacks like on_top_of; "north of" is directional
(a phrase the NER never saw in training, unlike "above", which it learned as a novel relation)."""

PHRASINGS = {"above": "above\nright above\nkeywords: above\n",
             "north_of": "to the north of\nnorth of\nkeywords: north\n"}

SCRIPT = r"""
@scene scene.json
# "above": understood, not known yet, shown by the simulated person, then performed on the plate
> put the cup above the plate
? grounded command above
? reply ~ ^I am sorry, I don't know what 'above' means yet, can you show me what to do\?$
? state wait_for_cue
/demo
? reply ~ the person shows where the cup goes
> put it here
? reply ~ ^Thanks, I think I now know the meaning of 'above' a bit better\.$
? demonstrations above 1
/move cup -0.30 -0.12
> put the cup above the plate
? reply ~ ^OK, I will put the cup above the plate\.$
? reply ~ ^Done\.$
? near cup 0.0 0.05 0.08
/scene
? reply ~ ^cup \(cylinder\) at x=\S+ y=\S+ z=0\.07\d$
# "north of": shown by the person's own hand (/move), then performed behind the plate
/move cup -0.30 -0.12
> put the cup north of the plate
? grounded command north_of
? reply ~ ^I am sorry, I don't know what 'to the north of' means yet, can you show me what to do\?$
/move cup 0.0 0.25
> put it here
? reply ~ ^Thanks, I think I now know the meaning of 'to the north of' a bit better\.$
? demonstrations north_of 1
/move cup -0.30 -0.12
> put the cup to the north of the plate
? reply ~ ^OK, I will put the cup to the north of the plate\.$
? reply ~ ^Done\.$
? near cup 0.0 0.25 0.03
"""


def _templates_with_new_records(directory: Path) -> Path:
    """templates/ copied to `directory`, plus the new records and their phrasings files."""
    copy = directory / "templates"
    shutil.copytree(templates_dir(), copy)
    with open(copy / "relations.toml", "a", encoding="utf-8") as fh:
        fh.write(RECORDS)
    for rid, text in PHRASINGS.items():
        (copy / "commands" / f"{rid}.txt").write_text(text, encoding="utf-8")
    return copy


def _probe(tmp_path: Path, code: str) -> str:
    """What `code` prints in a fresh process on the templates with the new records."""
    env = os.environ | {"SPATIAL_TEACH_TEMPLATES": str(_templates_with_new_records(tmp_path))}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_a_relation_added_as_one_record_is_understood_shown_and_performed(tmp_path: Path) -> None:
    templates = _templates_with_new_records(tmp_path)
    shutil.copy(ROOT / "tests" / "dialogue" / "scripts" / "scene.json", tmp_path / "scene.json")
    script = tmp_path / "new_relations.txt"
    script.write_text(SCRIPT, encoding="utf-8")
    env = os.environ | {"SPATIAL_TEACH_TEMPLATES": str(templates)}
    done = subprocess.run([sys.executable, "-m", "app", "run", str(script), "--no-record"],
                          capture_output=True, text=True, timeout=300, env=env)
    assert done.returncode == 0, f"{done.stdout}\n{done.stderr}"
    assert "all expectations met" in done.stdout


def test_the_new_records_join_the_registry_the_baselines_and_the_person_in_order(tmp_path: Path) -> None:
    probe = ("from agent.core.relations import DEFAULT_RELATIONS, STACKING;"
             "from agent.model.baselines import BASELINES;"
             "from sim.person import SimulatedPerson;"
             "p = SimulatedPerson();"
             "print([s.id for s in DEFAULT_RELATIONS][-2:], STACKING, list(BASELINES)[-2:],"
             " p.knows('above') and p.knows('north_of'))")
    assert _probe(tmp_path, probe) == ("['above', 'north_of'] ('on_top_of', 'above') ['above', 'north_of'] True")


def test_the_new_records_rules_and_offsets_are_used_as_written(tmp_path: Path) -> None:
    """The record's judge (azimuth 90 degrees: behind) and baseline (+y) are what the parts apply,
    so a record with the direction flipped would fail here."""
    scene = ROOT / "tests" / "dialogue" / "scripts" / "scene.json"
    probe = ("import numpy as np;"
             "from agent.core.world import Task;"
             "from agent.model.baselines import BASELINES;"
             "from sim.person import SimulatedPerson;"
             "from sim.scenes import load_scene;"
             f"scene = load_scene({str(scene)!r});"
             "at = {o.name: np.asarray(o.position) for o in scene.objects};"
             "plate = at['plate'] * (1, 1, 0) + at['cup'] * (0, 0, 1);"  # the cup's resting height
             "task = Task(scene, 'north_of', 'cup', ('plate',));"
             "p = SimulatedPerson();"
             "behind, right = np.add(plate, (0.0, 0.25, 0.0)), np.add(plate, (0.25, 0.0, 0.0));"
             "proposed = BASELINES['north_of'].propose(task, 1, np.random.default_rng(0))[0];"
             "print(p.judge(task, behind), p.judge(task, right), bool(proposed[1] > plate[1] + 0.1),"
             " bool(abs(proposed[0] - plate[0]) < 0.05))")
    assert _probe(tmp_path, probe) == "True False True True"
