"""The only place a spaCy pipeline is loaded and assembled.

The trained role NER (tok2vec + ner, nlu/model/) gets an entity ruler *before* it that marks
every known relation phrasing as RELATION with the relation's id, so relations added at run time
("next to", taught in conversation) are recognised without retraining; the NER respects the
ruler's spans and labels the target and references around them.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from agent.core.errors import RobotError
from nlu.train import DEFAULT_MODEL_DIR, rebuild_command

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
        raise ModelMissingError(f"no trained language model at {path}; build it with `{rebuild_command(path)}`")
    # The tokenizer's rules are all read from the model (Tokenizer.from_disk resets every one of
    # them first), so building the language's default tokenizer beforehand, 2700 special cases
    # and four regexes, is wasted start-up: it is built bare instead.
    spacy.registry.tokenizers.register(BARE_TOKENIZER, func=_bare_tokenizer)
    try:
        nlp = spacy.load(path, config={"nlp": {"tokenizer": {"@tokenizers": BARE_TOKENIZER}}})
    except (ValueError, KeyError, TypeError, OSError) as e:  # a damaged meta.json, config.cfg or weights file
        reason = next((line.strip()[:200] for line in str(e).splitlines() if line.strip()), type(e).__name__)
        raise ModelMissingError(f"the language model at {path} cannot be loaded ({reason}); "
                                f"rebuild it with `{rebuild_command(path)}`") from None
    nlp.add_pipe("entity_ruler", name=RULER, before="ner", config={"phrase_matcher_attr": "LOWER"})
    _install_direct_tok2vec(nlp)
    logger.debug("loaded %s: %s", path, nlp.pipe_names)
    return nlp


# --- the token vectors of one utterance, without thinc's layer plumbing ---------------------------

_PROBES = ("Between the fork and the spoon, put the plate", "uh move the daxlokfen a bit closer to it please",
           "No.", "x")


def _install_direct_tok2vec(nlp: Any) -> None:
    """Compute tok2vec's output with the same thinc ops it uses, called directly.

    For one short utterance most of tok2vec's time is thinc's per-layer plumbing (list/ragged
    conversions, parameter look-ups, back-prop closures), not arithmetic. `_DirectTok2Vec` runs the
    same operations in the same order (hash embeddings, maxout, layer norm, windowed residual
    blocks, the padding between documents), so its vectors are bit-identical; this is checked on
    probe sentences here, and the component keeps thinc's forward pass if the check fails or the
    architecture is another one.
    """
    if "tok2vec" not in nlp.pipe_names:
        return
    component = nlp.get_pipe("tok2vec")
    try:
        direct = _DirectTok2Vec(component.model)
        same = all(_same(direct(doc), component.model.predict([doc])[0])
                   for doc in map(nlp.make_doc, _PROBES))
    except (AttributeError, IndexError, KeyError, ValueError) as e:  # another architecture
        logger.debug("tok2vec kept as it is: %s", e)
        return
    if not same:
        logger.debug("tok2vec kept as it is: the direct forward pass differs")
        return
    thinc_predict = component.predict

    def predict(docs: Sequence[Any]) -> Any:
        if all(len(doc) for doc in docs):
            return [direct(doc) for doc in docs]
        return thinc_predict(docs)

    component.predict = predict


def _same(a: Any, b: Any) -> bool:
    import numpy

    return bool(a.shape == b.shape and a.dtype == b.dtype and numpy.array_equal(a, b))


class _DirectTok2Vec:
    """spacy.Tok2Vec.v2 = MultiHashEmbed.v2 (no static vectors) >> MaxoutWindowEncoder.v2, forward only."""

    def __init__(self, model: Any) -> None:
        nodes = list(model.walk())
        names = [n.name for n in nodes]
        if names.count("extract_features") != 1 or "static_vectors" in names or "dropout" not in names:
            raise ValueError("not the expected tok2vec layers")
        self.ops = model.ops
        self.columns = next(n for n in nodes if n.name == "extract_features").attrs["columns"]
        self.embeds = [(n.attrs["column"], n.attrs["seed"], n.get_param("E")) for n in nodes if n.name == "hashembed"]
        maxouts = [n for n in nodes if n.name == "maxout"]
        norms = [n for n in nodes if n.name == "layernorm"]
        windows = [n for n in nodes if n.name == "expand_window"]
        residuals = [n for n in nodes if n.name.startswith("residual(") and ">>residual(" not in n.name]
        arrays = [n for n in nodes if n.name.startswith("with_array(") and n.name.count("residual(")]
        if (len(self.embeds) != len(self.columns) or len(maxouts) != len(norms) or len(maxouts) != len(windows) + 1
                or len(residuals) != len(windows) or len(arrays) != 1):
            raise ValueError("not the expected tok2vec layers")
        self.layers = [self._maxout_norm(m, n) for m, n in zip(maxouts, norms)]
        self.windows = [w.attrs["window_size"] for w in windows]
        self.pad = arrays[0].attrs["pad"]

    def _maxout_norm(self, maxout: Any, norm: Any) -> Callable[[Any], Any]:
        ops = self.ops
        nO, nP, nI = (maxout.get_dim(d) for d in ("nO", "nP", "nI"))
        W = ops.reshape2f(maxout.get_param("W"), nO * nP, nI)
        b = ops.reshape1f(maxout.get_param("b"), nO * nP)
        G, shift = norm.get_param("G"), norm.get_param("b")

        xp = ops.xp
        n = xp.intp(nO)

        def forward(X: Any) -> Any:  # thinc.layers.maxout.forward, then layernorm.forward
            Y = ops.gemm(X, W, trans2=True)
            Y += b
            best, _ = ops.maxout(ops.reshape3f(Y, Y.shape[0], nO, nP))
            # X.mean and X.var as numpy computes them (sum, then divide by the count as intp), with
            # the deviation from the mean computed once instead of twice.
            mu = xp.add.reduce(best, axis=1, keepdims=True)
            mu = xp.true_divide(mu, n, out=mu, casting="unsafe")
            dev = best - mu
            var = xp.add.reduce(dev * dev, axis=1, keepdims=True)
            var = xp.true_divide(var, n, out=var, casting="unsafe") + 1e-08
            out = dev * var ** (-1.0 / 2.0) * G
            out += shift
            return out

        return forward

    def __call__(self, doc: Any) -> Any:
        ops = self.ops
        ids = ops.asarray2i(doc.to_array(self.columns), dtype="uint64")
        X = ops.xp.hstack([ops.gather_add(E, ops.hash(ops.as_contig(ids[:, c], dtype="uint64"), seed) % E.shape[0])
                           for c, seed, E in self.embeds])
        X = ops.flatten([self.layers[0](X)], pad=self.pad)
        for nW, layer in zip(self.windows, self.layers[1:]):
            X = X + layer(ops.seq2col(X, nW))
        return X[self.pad:self.pad + len(doc)]  # ops.unflatten of one document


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



def kind_classifier(nlp: Any) -> Callable[[str], dict[str, float]] | None:
    """The kind classifier of the pipeline (nlu/kinds.py): utterance -> score per kind, summing to 1;
    None if the model has none (one trained before it). It is a disabled component, so reading a
    clause with the NER does not run it; it runs alone on the utterance as kinds.kind_text writes it."""
    from nlu.kinds import kind_text
    from nlu.train import KIND

    if KIND not in nlp.component_names:
        return None
    textcat = nlp.get_pipe(KIND)
    labels = tuple(textcat.labels)

    def scores(text: str) -> dict[str, float]:
        row = textcat.predict([nlp.make_doc(kind_text(text))])[0]
        return {label: float(s) for label, s in zip(labels, row)}

    return scores
