"""Text forms people and speech recognisers produce, brought to one form before anything reads them.

Fullwidth letters and other compatibility forms (NFKC), curly quotes, typographic dashes and
ellipses are written as plain ASCII, so "ｐｕｔ the cup “left of” the plate —" reads like its
plain spelling. Case is left alone (the tokenizer's NORM feature folds it).
"""

from __future__ import annotations

import re
import unicodedata

_TRANSLATE = str.maketrans({
    "\u2018": "'", "\u2019": "'", "\u201a": "'", "\u201b": "'", "\u2032": "'", "\u00b4": "'", "`": "'",
    "\u201c": '"', "\u201d": '"', "\u201e": '"', "\u00ab": '"', "\u00bb": '"', "\u2033": '"',
    "\u2010": "-", "\u2011": "-", "\u2012": " - ", "\u2013": " - ", "\u2014": " - ", "\u2015": " - ",
    "\u2212": "-", "\u2026": "...", "\u00a0": " ", "\u200b": "",
})
_CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f]")


def plain(text: str) -> str:
    """The utterance in plain ASCII punctuation and NFKC letters, whitespace collapsed."""
    t = unicodedata.normalize("NFKC", text).translate(_TRANSLATE)
    return " ".join(_CONTROL.sub(" ", t).split())
