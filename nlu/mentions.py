"""spaCy Doc -> plain mention records. spaCy types stop here; grounding sees only these."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Mention:
    """A recognised role phrase, as word indices into `Parsed.words`."""

    label: str
    """"TARGET", "RELATION" or "REFERENCE"."""
    start: int
    end: int
    """Exclusive."""
    relation_id: str | None = None
    """Set when the relation ruler matched a known phrase exactly."""


@dataclass(frozen=True)
class Parsed:
    """The utterance as lower-cased words (punctuation tokens kept, spaces dropped) and its mentions."""

    text: str
    words: tuple[str, ...]
    mentions: tuple[Mention, ...]

    def span(self, m: Mention) -> tuple[str, ...]:
        return self.words[m.start:m.end]


def from_doc(doc: Any) -> Parsed:
    """Mentions of a processed Doc (its entities, whether from the NER or the relation ruler)."""
    index: dict[int, int] = {}
    words: list[str] = []
    for tok in doc:
        if tok.is_space:
            continue
        index[tok.i] = len(words)
        words.append(tok.lower_.lstrip("'’") or tok.lower_)  # "'s" -> "s", as nlu.names splits names
    mentions = []
    for ent in doc.ents:
        kept = [index[t.i] for t in ent if t.i in index]
        if not kept:
            continue
        mentions.append(Mention(ent.label_, kept[0], kept[-1] + 1, ent.ent_id_ or None))
    return Parsed(doc.text, tuple(words), tuple(mentions))
