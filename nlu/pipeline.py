"""The only place a spaCy pipeline is loaded and assembled.

The trained role NER (tok2vec + ner, nlu/model/) gets an entity ruler *before* it that marks
every known relation phrasing as RELATION with the relation's id, so relations added at run time
("next to", taught in conversation) are recognised without retraining; the NER respects the
ruler's spans and labels the target and references around them.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any, Mapping, Sequence

from agent.core.errors import RobotError
from nlu.train import DEFAULT_MODEL_DIR

logger = logging.getLogger(__name__)

RULER = "relation_ruler"
BARE_TOKENIZER = "spatial_teach.BareTokenizer.v1"


class ModelMissingError(RobotError):
    """No trained pipeline where one was expected (a bad --model path, or a checkout without nlu/model)."""

    exit_code = 4


def load(model_path: Path | None = None) -> Any:
    """spacy.load of the trained model (the packaged one by default), with an empty relation ruler."""
    import spacy

    path = Path(model_path) if model_path is not None else DEFAULT_MODEL_DIR
    if not (path / "meta.json").is_file():
        raise ModelMissingError(f"no trained language model at {path}; build it with `spatial-teach nlu train`")
    # The tokenizer's rules are all read from the model (Tokenizer.from_disk resets every one of
    # them first), so building the language's default tokenizer beforehand, 2700 special cases
    # and four regexes, is wasted start-up: it is built bare instead.
    spacy.registry.tokenizers.register(BARE_TOKENIZER, func=_bare_tokenizer)
    nlp = spacy.load(path, config={"nlp": {"tokenizer": {"@tokenizers": BARE_TOKENIZER}}})
    nlp.add_pipe("entity_ruler", name=RULER, before="ner", config={"phrase_matcher_attr": "LOWER"})
    logger.debug("loaded %s: %s", path, nlp.pipe_names)
    return nlp


def _bare_tokenizer() -> Any:
    from spacy.tokenizer import Tokenizer

    def make(nlp: Any) -> Any:
        return Tokenizer(nlp.vocab)

    return make


def set_relation_phrases(nlp: Any, phrases: Mapping[str, Sequence[str]]) -> None:
    """Replace the ruler's patterns: relation id -> its phrasings (longest match wins)."""
    ruler = nlp.get_pipe(RULER)
    ruler.clear()
    ruler.add_patterns([{"label": "RELATION", "pattern": p, "id": rid}
                        for rid, ps in phrases.items() for p in ps])
