"""A small evaluation equals its committed reference: a change to the person, the judge, the
planner or a learner shows here, and the references are re-pinned on purpose
(`.venv/bin/python -m tests.regression.references`, see that module)."""

from __future__ import annotations

import json

import pytest

from tests.regression.references import learners, reference_path, small_report

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("learner", learners())
def test_a_small_evaluation_reproduces_its_committed_reference(learner):
    path = reference_path(learner)
    assert path.exists(), f"no reference for {learner}: run `.venv/bin/python -m tests.regression.references {learner}`"
    reference = json.loads(path.read_text(encoding="utf-8"))
    report = json.loads(json.dumps(small_report(learner)))  # tuples -> lists, as the file holds them
    assert report["summary"] == reference["summary"], "summary changed (re-pin on purpose, see tests/regression/references.py)"
    assert report == reference
