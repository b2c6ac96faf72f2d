"""A trigram language model in ARPA format, estimated from sentences (pure; no I/O).

Interpolated absolute discounting written as a back-off model, which is what pocketsphinx
reads: for a history h with count c(h), a seen word gets (c(h,w) - D) / c(h) plus its share
of the mass D * N1+(h) / c(h) given to the lower order; the back-off weight of h makes the
unseen words' lower-order probabilities sum to what is left.
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict

START, END = "<s>", "</s>"
DISCOUNT = 0.5


def _counts(sentences: list[list[str]]) -> list[Counter[tuple[str, ...]]]:
    counts: list[Counter[tuple[str, ...]]] = [Counter(), Counter(), Counter()]
    for words in sentences:
        toks = [START, *words, END]
        for i in range(len(toks)):
            for order in (1, 2, 3):
                if i + order <= len(toks):
                    counts[order - 1][tuple(toks[i:i + order])] += 1
    return counts


def arpa(sentences: list[list[str]], discount: float = DISCOUNT) -> str:
    """The ARPA text of a trigram model of `sentences` (each a list of words)."""
    c1, c2, c3 = _counts(sentences)
    vocab = sorted({w for (w,) in c1} | {START, END})
    total = sum(n for (w,), n in c1.items() if w != START)
    # unigrams: discounted, the freed mass spread uniformly (so every word has p > 0)
    p1: dict[tuple[str, ...], float] = {}
    words = [w for w in vocab if w != START]
    freed = discount * len(words) / total
    for w in words:
        p1[(w,)] = (c1[(w,)] - discount) / total + freed / len(words) if c1[(w,)] else freed / len(words)
    probs: list[dict[tuple[str, ...], float]] = [p1, {}, {}]
    backoff: list[dict[tuple[str, ...], float]] = [{}, {}, {}]
    for order, counts in ((2, c2), (3, c3)):
        by_history: dict[tuple[str, ...], list[tuple[str, int]]] = defaultdict(list)
        for gram, n in counts.items():
            by_history[gram[:-1]].append((gram[-1], n))
        lower = probs[order - 2]
        for h, seen in by_history.items():
            ch = sum(n for _, n in seen)
            alpha = discount * len(seen) / ch
            seen_lower = 0.0
            for w, n in seen:
                pl = _lower(probs, backoff, (*h[1:], w))
                probs[order - 1][(*h, w)] = (n - discount) / ch + alpha * pl
                seen_lower += pl
            left = 1.0 - sum(probs[order - 1][(*h, w)] for w, _ in seen)
            backoff[order - 2][h] = max(left, 1e-12) / max(1.0 - seen_lower, 1e-12)
        del lower
    lines = ["\\data\\"] + [f"ngram {k + 1}={len(probs[k]) + (1 if k == 0 else 0)}" for k in range(3)] + [""]
    for k in range(3):
        lines.append(f"\\{k + 1}-grams:")
        if k == 0:
            lines.append(f"-99.0000\t{START}\t{math.log10(backoff[0].get((START,), 1.0)):.4f}")
        for gram in sorted(probs[k]):
            text = f"{math.log10(probs[k][gram]):.4f}\t{' '.join(gram)}"
            if k < 2 and gram in backoff[k]:
                text += f"\t{math.log10(backoff[k][gram]):.4f}"
            lines.append(text)
        lines.append("")
    lines.append("\\end\\")
    return "\n".join(lines) + "\n"


def _lower(probs: list[dict[tuple[str, ...], float]], backoff: list[dict[tuple[str, ...], float]],
           gram: tuple[str, ...]) -> float:
    """p(w | shorter history) through the back-off chain."""
    order = len(gram)
    if gram in probs[order - 1]:
        return probs[order - 1][gram]
    if order == 1:
        return 1e-12
    return backoff[order - 2].get(gram[:-1], 1.0) * _lower(probs, backoff, gram[1:])


class BackoffModel:
    """An ARPA back-off model read back, to score word sequences (what whisper's n-best is re-ranked with)."""

    def __init__(self, text: str) -> None:
        self.logp: dict[tuple[str, ...], float] = {}
        self.backoff: dict[tuple[str, ...], float] = {}
        order = 0
        for line in text.splitlines():
            if line.startswith("\\") and line.endswith("-grams:"):
                order = int(line[1])
            elif order and line and not line.startswith("\\"):
                cols = line.split("\t")
                gram = tuple(cols[1].split())
                self.logp[gram] = float(cols[0])
                if len(cols) > 2:
                    self.backoff[gram] = float(cols[2])
        self.order = max((len(g) for g in self.logp), default=1)
        self.unknown = min((p for g, p in self.logp.items() if len(g) == 1 and g != (START,)), default=-99.0)
        """log10 probability given to a word the model does not know: its least likely word's."""

    def word_log10(self, history: tuple[str, ...], word: str) -> float:
        """log10 p(word | history) through the back-off chain (the history cut to the model's order)."""
        history = history[len(history) - min(len(history), self.order - 1):]
        gram = (*history, word)
        if gram in self.logp:
            return self.logp[gram]
        if not history:
            return self.unknown
        return self.backoff.get(history, 0.0) + self.word_log10(history[1:], word)

    def log10(self, words: list[str]) -> float:
        """log10 p(<s> words </s>)."""
        toks = [START, *words, END]
        return sum(self.word_log10(tuple(toks[max(0, i - self.order + 1):i]), toks[i]) for i in range(1, len(toks)))
