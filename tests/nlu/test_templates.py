from __future__ import annotations

import shutil
from pathlib import Path

from agent.core.relations import DEFAULT_RELATIONS
from nlu.templates import Templates, templates_hash
from nlu.train import DEFAULT_MODEL_DIR, is_stale, read_record


def test_every_relation_has_a_template_file_with_its_formats_md_phrase():
    t = Templates.load()
    for spec in DEFAULT_RELATIONS:
        assert spec.id in t.relations, spec.id
        assert spec.phrase in t.relations[spec.id].phrases, spec.id


def test_every_relation_has_several_phrasings():
    t = Templates.load()
    assert all(len(r.phrases) >= 3 for r in t.relations.values())


def test_no_phrasing_belongs_to_two_relations():
    t = Templates.load()
    seen: dict[str, str] = {}
    for r in t.relations.values():
        for p in r.phrases:
            assert seen.setdefault(p, r.id) == r.id, p


def test_novel_relation_phrases_are_not_phrasings_of_known_relations():
    t = Templates.load()
    known = {p for r in t.relations.values() for p in r.phrases}
    assert not known & set(t.novel_relations)


def test_every_error_code_has_a_sentence():
    from agent.core.outcomes import ERROR_CODES

    messages = Templates.load().messages
    assert set(ERROR_CODES) <= set(messages)


def test_the_shipped_model_was_trained_from_the_current_templates():
    record = read_record(DEFAULT_MODEL_DIR)
    assert record is not None, "no nlu/model/training.json: run `spatial-teach nlu train --replace`"
    assert record["templates_sha256"] == templates_hash(), "templates changed: run `spatial-teach nlu train --replace`"
    assert not is_stale(DEFAULT_MODEL_DIR)


def test_editing_a_template_changes_the_hash(tmp_path: Path):
    from agent.core.paths import templates_dir

    copy = tmp_path / "templates"
    shutil.copytree(templates_dir(), copy)
    before = templates_hash(copy)
    with open(copy / "commands" / "right_of.txt", "a", encoding="utf-8") as fh:
        fh.write("rightish of\n")
    assert templates_hash(copy) != before
    assert is_stale(DEFAULT_MODEL_DIR, copy)
