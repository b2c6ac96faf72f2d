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
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np

from agent.core.outputs import check_folder, replace_folder, write_atomically, write_binary_atomically
from nlu.fingerprint import training_environment
from nlu.kinds import KINDS, KindTemplates, synthesise_kinds
from nlu.synthesis import SYNTHESIS_VERSION, Annotated, synthesise
from nlu.templates import Templates, templates_hash, training_files

logger = logging.getLogger(__name__)

PACKAGE_DIR = Path(__file__).resolve().parent
CONFIG_PATH = PACKAGE_DIR / "config.cfg"
KIND_CONFIG_PATH = PACKAGE_DIR / "kind.cfg"
KIND = "kind"
"""The kind classifier's component in the shipped pipeline (disabled: the understander calls it itself)."""
DEFAULT_MODEL_DIR = PACKAGE_DIR / "model"
RECORD_NAME = "training.json"


@dataclass(frozen=True)
class TrainingSettings:
    seed: int = 0
    n_train: int = 4000
    n_dev: int = 400
    max_steps: int | None = None
    """None keeps config.cfg's cap."""

    @property
    def n_kind_train(self) -> int:
        """Sentences of the kind classifier: four times the NER's (they are short and cheap, and each
        of its 18 kinds needs its own share; fewer made borderline utterances flip between builds)."""
        return self.n_train * 4

    @property
    def n_kind_dev(self) -> int:
        return self.n_dev * 4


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
    write_binary_atomically(path, db.to_bytes())


def _kind_docbin(sentences: list[tuple[str, str]], path: Path) -> None:
    import spacy
    from spacy.tokens import DocBin

    nlp = spacy.blank("en")
    db = DocBin()
    for text, kind in sentences:
        doc = nlp.make_doc(text)
        doc.cats = {k: float(k == kind) for k in KINDS}
        db.add(doc)
    write_binary_atomically(path, db.to_bytes())


def training_record(templates_dir: Path | None, settings: TrainingSettings) -> dict[str, Any]:
    """What a model is trained from; compared against later to detect a stale model."""
    import spacy

    from agent.core.paths import templates_dir as default_templates_dir

    d = Path(templates_dir) if templates_dir is not None else default_templates_dir()
    return {
        "templates_sha256": templates_hash(d),
        "template_files": {f.relative_to(d).as_posix(): _sha256(f) for f in training_files(d)},
        "config_sha256": _sha256(CONFIG_PATH),
        "kind_config_sha256": _sha256(KIND_CONFIG_PATH),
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
        or record.get("kind_config_sha256") != _sha256(KIND_CONFIG_PATH)
        or record.get("synthesis_version") != SYNTHESIS_VERSION
    )


def _forget_corpus_paths(config: Path) -> None:
    """The saved config names the temporary corpus files; blank them so that two trainings with the
    same seed leave byte-identical model directories (and no dangling /tmp paths)."""
    text = re.sub(r'(?m)^(train|dev) = ".*"$', r"\1 = null", config.read_text(encoding="utf-8"))
    write_atomically(config, lambda fh: fh.write(text))


_MODEL_FILES = frozenset({"config.cfg", "meta.json", "tokenizer", "vocab", RECORD_NAME})
_RECORD_KEYS = frozenset({"templates_sha256", "config_sha256", "synthesis_version", "spacy_version", "environment"})
"""The project's marker: a record file this module wrote carries these (training_record's) fields."""


def _not_ours(output: Path) -> str | None:
    """None if `output` is a model this module wrote: only the files and component folders of a spaCy
    model, and its own record (training.json with the fields training_record writes, the project's
    marker); else what is foreign about it, in a few words."""
    def load(name: str) -> object:
        try:
            return json.loads((output / name).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None

    meta, record = load("meta.json"), load(RECORD_NAME)
    components: set[str] = set()
    for key in ("pipeline", "components"):  # "components" also lists the disabled ones (the kind classifier)
        listed = meta.get(key, []) if isinstance(meta, dict) else []
        components |= {c for c in listed if isinstance(c, str)} if isinstance(listed, list) else set()
    foreign = sorted({p.name for p in output.iterdir()} - _MODEL_FILES - components)
    if foreign:
        return ", ".join(foreign[:3])
    if not isinstance(record, dict) or not _RECORD_KEYS <= record.keys() or not isinstance(meta, dict):
        return f"no {RECORD_NAME} and meta.json of a model `spatial-teach nlu train` wrote"
    return None


def _scores_in_label_order(meta_path: Path) -> dict[str, Any]:
    """meta.json with its per-label scores in label order. spaCy adds a label to them when it
    first meets it, and a label first met among wrongly predicted spans comes out of a set, in
    an order that depends on the hash seed: the same model would be written two ways."""
    meta = json.loads(meta_path.read_text(encoding="utf-8"))
    performance = meta.get("performance")
    if isinstance(performance, dict):
        for key, value in performance.items():
            if key.endswith("_per_type") and isinstance(value, dict):
                performance[key] = dict(sorted(value.items()))
        write_atomically(meta_path, lambda fh: fh.write(json.dumps(meta, indent=2) + "\n"))
    return dict(meta)


def train_model(
    output: Path,
    templates_dir: Path | None = None,
    settings: TrainingSettings = TrainingSettings(),
) -> dict[str, Any]:
    """Synthesise, train with `spacy train`, install model-best at `output`; returns the record.

    Raises OutputError before training if `output` holds anything but a model this module wrote."""
    from spacy.cli.train import train

    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    check_folder(output, _not_ours)  # before minutes of training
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
        meta = _scores_in_label_order(best / "meta.json")
        record["dev_scores"] = {k: v for k, v in meta.get("performance", {}).items() if k.startswith("ents")}
        record["kind_dev_scores"] = _train_kind(templates, templates_dir, settings, work, best)
        _forget_corpus_paths(best / "config.cfg")
        write_atomically(best / RECORD_NAME, lambda fh: fh.write(json.dumps(record, indent=2, sort_keys=True) + "\n"))
        replace_folder(output, best, _not_ours)
    return record


def _train_kind(templates: Templates, templates_dir: Path | None, settings: TrainingSettings, work: Path,
                best: Path) -> dict[str, Any]:
    """Train the kind classifier (kind.cfg) apart from the NER and add it, disabled, to the NER's
    pipeline at `best`; returns its dev scores. Its own streams of the one seed (3 and 4)."""
    import spacy
    from spacy.cli.train import train

    from agent.core.paths import templates_dir as default_templates_dir

    kinds = KindTemplates.load(Path(templates_dir) if templates_dir is not None else default_templates_dir())
    _kind_docbin(synthesise_kinds(templates, kinds, settings.n_kind_train, np.random.default_rng([settings.seed, 3])),
                 work / "kind-train.spacy")
    _kind_docbin(synthesise_kinds(templates, kinds, settings.n_kind_dev, np.random.default_rng([settings.seed, 4])),
                 work / "kind-dev.spacy")
    overrides: dict[str, Any] = {"paths.train": str(work / "kind-train.spacy"),
                                 "paths.dev": str(work / "kind-dev.spacy"), "system.seed": settings.seed}
    if settings.max_steps is not None:
        overrides["training.max_steps"] = settings.max_steps
    train(KIND_CONFIG_PATH, work / "kind-out", use_gpu=-1, overrides=overrides)
    kind_best = work / "kind-out" / "model-best"
    kind_meta = json.loads((kind_best / "meta.json").read_text(encoding="utf-8"))
    nlp = spacy.load(best)
    nlp.add_pipe(KIND, source=spacy.load(kind_best))
    nlp.disable_pipe(KIND)
    performance = kind_meta.get("performance", {})
    nlp.meta["performance"] = {**nlp.meta.get("performance", {}),
                               **{k: v for k, v in performance.items() if k.startswith("cats")}}
    nlp.to_disk(best)  # the assembled pipeline in the NER's place (all of it was read by spacy.load)
    return {k: v for k, v in performance.items() if k in ("cats_score", "cats_macro_f", "cats_micro_f")}
