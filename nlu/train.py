"""Training the role NER from templates/ with spaCy's config system (nlu/config.cfg).

`train_model` synthesises train and dev sentences (seeded), writes them as DocBins, runs
`spacy train` and installs model-best at the output directory with a sidecar `training.json`
recording what it was trained from (the templates' hash, seed, sizes, spaCy version, the
environment that decides the bits: nlu/fingerprint.py) and its dev scores. The shipped model
lives in nlu/model/; tests compare its recorded hash with the current templates, so a template
edit without retraining is caught, and rebuild it to check that it is what training gives.
"""

from __future__ import annotations

import hashlib
import json
import logging
import re
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np

from agent.core.outputs import OutputError
from nlu.fingerprint import training_environment
from nlu.synthesis import SYNTHESIS_VERSION, Annotated, synthesise
from nlu.templates import Templates, templates_hash, training_files

logger = logging.getLogger(__name__)

PACKAGE_DIR = Path(__file__).resolve().parent
CONFIG_PATH = PACKAGE_DIR / "config.cfg"
DEFAULT_MODEL_DIR = PACKAGE_DIR / "model"
RECORD_NAME = "training.json"


@dataclass(frozen=True)
class TrainingSettings:
    seed: int = 0
    n_train: int = 4000
    n_dev: int = 400
    max_steps: int | None = None
    """None keeps config.cfg's cap."""


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _docbin(sentences: list[Annotated], path: Path) -> None:
    import spacy
    from spacy.tokens import DocBin, Span

    nlp = spacy.blank("en")
    db = DocBin()
    for a in sentences:
        doc = nlp.make_doc(a.text)
        spans = [doc.char_span(s, e, label=lab) for s, e, lab in a.spans]
        if any(s is None for s in spans):  # misaligned spans are silently ignored by spaCy: refuse them
            raise ValueError(f"span not on token boundaries in synthesised sentence {a.text!r}")
        doc.ents = cast("list[Span]", spans)  # none is None: checked just above
        db.add(doc)
    db.to_disk(path)


def training_record(templates_dir: Path | None, settings: TrainingSettings) -> dict[str, Any]:
    """What a model is trained from; compared against later to detect a stale model."""
    import spacy

    from agent.core.paths import templates_dir as default_templates_dir

    d = Path(templates_dir) if templates_dir is not None else default_templates_dir()
    return {
        "templates_sha256": templates_hash(d),
        "template_files": {f.relative_to(d).as_posix(): _sha256(f) for f in training_files(d)},
        "config_sha256": _sha256(CONFIG_PATH),
        "synthesis_version": SYNTHESIS_VERSION,
        "seed": settings.seed,
        "n_train": settings.n_train,
        "n_dev": settings.n_dev,
        "max_steps": settings.max_steps,
        "spacy_version": spacy.__version__,
        "environment": training_environment(),
    }


def read_record(model_dir: Path = DEFAULT_MODEL_DIR) -> dict[str, Any] | None:
    path = Path(model_dir) / RECORD_NAME
    if not path.is_file():
        return None
    data: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
    return data


def rebuild_command(model_dir: Path) -> str:
    """The command that (re)builds the model at `model_dir`."""
    if Path(model_dir).resolve() == DEFAULT_MODEL_DIR.resolve():
        return "spatial-teach nlu train --replace"
    return f"spatial-teach nlu train --output {model_dir}"


def is_stale(model_dir: Path = DEFAULT_MODEL_DIR, templates_dir: Path | None = None) -> bool:
    """True if the model is missing or was trained from other templates or another config."""
    record = read_record(model_dir)
    if record is None:
        return True
    return (
        record.get("templates_sha256") != templates_hash(templates_dir)
        or record.get("config_sha256") != _sha256(CONFIG_PATH)
        or record.get("synthesis_version") != SYNTHESIS_VERSION
    )


def _forget_corpus_paths(config: Path) -> None:
    """The saved config names the temporary corpus files; blank them so that two trainings with the
    same seed leave byte-identical model directories (and no dangling /tmp paths)."""
    text = re.sub(r'(?m)^(train|dev) = ".*"$', r"\1 = null", config.read_text(encoding="utf-8"))
    config.write_text(text, encoding="utf-8")


_MODEL_FILES = frozenset({"config.cfg", "meta.json", "tokenizer", "vocab", RECORD_NAME})


def _check_replaceable(output: Path) -> None:
    """Refuse, before training, to replace anything but nothing, an empty directory or a model this
    module wrote (its record, meta.json, and only the files and component folders of a spaCy model)."""
    if not output.exists():
        return
    if not output.is_dir():
        raise OutputError(f"{output} is a file, not a model directory; refusing to overwrite it")
    entries = {p.name for p in output.iterdir()}
    if not entries:
        return
    try:
        components = set(json.loads((output / "meta.json").read_text(encoding="utf-8")).get("pipeline", []))
    except (OSError, ValueError, AttributeError):
        components = set()
    if {RECORD_NAME, "meta.json"} <= entries and entries <= _MODEL_FILES | components:
        return
    foreign = sorted(entries - _MODEL_FILES - components) or sorted({RECORD_NAME, "meta.json"} - entries)
    raise OutputError(
        f"{output} is not a model `spatial-teach nlu train` wrote ({', '.join(foreign[:3])}); "
        "refusing to replace it: name a new or empty directory"
    )


def _install(best: Path, output: Path, record: dict[str, Any]) -> None:
    """Put the finished model at `output`, replacing the old one only once the new one is complete."""
    output.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{output.name}-", dir=output.parent))
    try:
        new = staging / "new"
        shutil.copytree(best, new)
        _forget_corpus_paths(new / "config.cfg")
        (new / RECORD_NAME).write_text(json.dumps(record, indent=2, sort_keys=True) + "\n", encoding="utf-8")
        if output.exists():
            output.rename(staging / "old")
        new.rename(output)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def train_model(
    output: Path,
    templates_dir: Path | None = None,
    settings: TrainingSettings = TrainingSettings(),
) -> dict[str, Any]:
    """Synthesise, train with `spacy train`, install model-best at `output`; returns the record.

    Raises OutputError before training if `output` holds anything but a model this module wrote."""
    from spacy.cli.train import train

    output = Path(output)
    _check_replaceable(output)
    templates = Templates.load(templates_dir)
    record = training_record(templates_dir, settings)
    with tempfile.TemporaryDirectory(prefix="spatial-teach-nlu-") as tmp:
        work = Path(tmp)
        # Independent streams for train and dev, both derived from the one seed.
        train_sents = synthesise(templates, settings.n_train, np.random.default_rng([settings.seed, 1]))
        dev_sents = synthesise(templates, settings.n_dev, np.random.default_rng([settings.seed, 2]))
        _docbin(train_sents, work / "train.spacy")
        _docbin(dev_sents, work / "dev.spacy")
        overrides: dict[str, Any] = {
            "paths.train": str(work / "train.spacy"),
            "paths.dev": str(work / "dev.spacy"),
            "system.seed": settings.seed,
        }
        if settings.max_steps is not None:
            overrides["training.max_steps"] = settings.max_steps
        logger.info("training on %d sentences (dev %d)", len(train_sents), len(dev_sents))
        train(CONFIG_PATH, work / "out", use_gpu=-1, overrides=overrides)
        best = work / "out" / "model-best"
        meta = json.loads((best / "meta.json").read_text(encoding="utf-8"))
        record["dev_scores"] = {k: v for k, v in meta.get("performance", {}).items() if k.startswith("ents")}
        _install(best, output, record)
    return record
