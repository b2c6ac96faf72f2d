"""The default recogniser: pocketsphinx (BSD) with a domain language model built from templates/.

pocketsphinx's wheel ships the US English acoustic model and a pronouncing dictionary, so
nothing is downloaded. Its general language model gets under half of our commands right; a
trigram model of the sentences of voice.corpus (~200 words) gets nearly all. That model is
built by `python -m voice.build` into voice/model/ and shipped, with the hash of the templates
it was made from, so a model older than its templates is found (`is_stale`).
"""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

import numpy as np

from agent.core.outputs import check_output, write_atomically
from agent.core.ports import Heard
from voice.audio import SAMPLE_RATE
from voice.denoise import Denoiser
from voice.errors import VoiceModelError
from voice.corpus import corpus_hash, normalise, sentences
from voice.language_model import arpa

logger = logging.getLogger(__name__)

MODEL_DIR = Path(__file__).resolve().parent / "model"
SILENCE = 300
"""Peak amplitude (of 32767) below which a recording is silence: the decoder would make up a word."""
LM_FILE, DICT_FILE, RECORD_FILE = "domain.lm", "domain.dict", "record.json"
DECODER: dict[str, Any] = {}
"""Decoder options over pocketsphinx's defaults: none (language weight, insertion penalty, beams, filler and
silence probabilities were measured on voice "joe" and left as they are: docs/speech.md)."""
WARPS = (0.8, 0.9, 1.0, 1.1, 1.2)
"""Vocal-tract-length warp factors, symmetric about 1 (chosen on voice "joe": docs/speech.md)."""
DENOISER = Denoiser()


def _pocketsphinx() -> Any:
    try:
        import pocketsphinx
    except ImportError:
        raise VoiceModelError('pocketsphinx is not installed: pip install -e ".[speech]"') from None
    return pocketsphinx


def pronunciations() -> dict[str, list[str]]:
    """The wheel's pronouncing dictionary: word -> its pronunciations (phone strings), the first the usual one."""
    ps = _pocketsphinx()
    out: dict[str, list[str]] = {}
    with open(Path(ps.get_model_path()) / "en-us" / "cmudict-en-us.dict", encoding="utf-8") as fh:
        for line in fh:
            word, _, phones = line.strip().partition(" ")
            if word:
                out.setdefault(word.split("(")[0], []).append(phones.strip())
    return out


def dictionary(words: Iterable[str], lexicon: dict[str, list[str]], variants: bool = True) -> str:
    """The pronouncing dictionary of `words` in pocketsphinx's format ("to(2) T IH"): every variant, or the first."""
    lines = []
    for w in words:
        for k, phones in enumerate(lexicon[w] if variants else lexicon[w][:1]):
            lines.append(f"{w} {phones}\n" if k == 0 else f"{w}({k + 1}) {phones}\n")
    return "".join(lines)


def build(model_dir: Path = MODEL_DIR, templates: Path | None = None, n: int = 20_000, seed: int = 0,
          variants: bool = True) -> dict[str, Any]:
    """Write the domain language model, its dictionary and a record of what it was built from.

    The same templates and seed write the same bytes (the build time is returned, not written)."""
    t0 = time.perf_counter()
    lexicon = pronunciations()
    kept, oov = [], set()
    for s in sentences(n, seed, templates):
        missing = [w for w in s.split() if w not in lexicon]
        if missing:
            oov.update(missing)
        elif s:
            kept.append(s.split())
    words = sorted({w for s in kept for w in s})
    model_dir.mkdir(parents=True, exist_ok=True)
    lm, dic = arpa(kept), dictionary(words, lexicon, variants)
    write_atomically(check_output(model_dir / LM_FILE, "text"), lambda fh: fh.write(lm))
    write_atomically(check_output(model_dir / DICT_FILE, "text"), lambda fh: fh.write(dic))
    record = {"corpus_sha256": corpus_hash(templates), "sentences": len(kept), "words": len(words),
              "unpronounceable": sorted(oov), "seed": seed}
    write_atomically(check_output(model_dir / RECORD_FILE, "json"), lambda fh: fh.write(json.dumps(record, indent=2) + "\n"))
    return {**record, "seconds": round(time.perf_counter() - t0, 2)}  # not in the file: a rebuild writes the same bytes


def read_record(model_dir: Path = MODEL_DIR) -> dict[str, Any] | None:
    try:
        return dict(json.loads((model_dir / RECORD_FILE).read_text(encoding="utf-8")))
    except (OSError, ValueError):
        return None


def is_stale(model_dir: Path = MODEL_DIR, templates: Path | None = None) -> bool:
    """True if the shipped model is missing or was built from other templates than these."""
    record = read_record(model_dir)
    return record is None or record.get("corpus_sha256") != corpus_hash(templates) or not (model_dir / LM_FILE).exists()


class PocketsphinxTranscriber:
    """A Transcriber (agent.core.ports): pocketsphinx decoding with the domain model.

    Before decoding, steady noise is taken out (`front_end`, voice.denoise). Each utterance is
    then decoded once per vocal-tract-length warp of the frequency axis (`warps`) and the decode
    the decoder itself scores best is kept: a speaker with a longer or shorter vocal tract than
    the acoustic model's average is heard as if nearer to it. Both were chosen on voice "joe"
    (docs/speech.md); `front_end=None, warps=(1.0,)` is the plain decoder.
    """

    name = "pocketsphinx"
    sample_rate = SAMPLE_RATE

    def __init__(self, model_dir: Path = MODEL_DIR, *, general: bool = False,
                 settings: dict[str, Any] | None = None, warps: Iterable[float] = WARPS,
                 front_end: Callable[[np.ndarray], np.ndarray] | None = DENOISER) -> None:
        self.model_dir = Path(model_dir)
        self.general = general
        """Use the wheel's general English model instead of ours (for comparison)."""
        self.settings = dict(DECODER if settings is None else settings)
        """pocketsphinx decoder options (its -name without the dash: lw, wip, beam, ...) over its defaults."""
        self.warps = tuple(sorted(set(warps), key=lambda a: (abs(a - 1.0), a)))
        """Frequency warp factors tried (pocketsphinx's inverse_linear warp), the unwarped first: it wins ties."""
        self.front_end = front_end
        self._decoder: Any = None
        self.load_seconds: float | None = None

    def setup(self) -> None:
        if self._decoder is not None:
            return
        ps = _pocketsphinx()
        t0 = time.perf_counter()
        options = dict(loglevel="FATAL", samprate=SAMPLE_RATE, cmn="batch", **self.settings)
        if not self.general:
            if read_record(self.model_dir) is None:
                raise VoiceModelError(f"no speech model in {self.model_dir}: build it with `python -m voice.build`")
            if is_stale(self.model_dir):
                logger.warning("the speech model in %s is older than templates/: rebuild it with `python -m voice.build`",
                               self.model_dir)
            options.update(lm=str(self.model_dir / LM_FILE), dict=str(self.model_dir / DICT_FILE))
        self._decoder = ps.Decoder(**options, warp_type="inverse_linear")
        self.load_seconds = time.perf_counter() - t0

    def transcribe(self, pcm: np.ndarray) -> Heard:
        self.setup()
        samples = np.asarray(pcm, dtype=np.int16)
        if samples.size == 0 or int(np.abs(samples.astype(np.int32)).max()) < SILENCE:
            return Heard("", 0.0, samples)
        raw = (self.front_end(samples) if self.front_end is not None else samples).tobytes()
        best = max((self.decode(raw, a) for a in self.warps), key=lambda r: r[0])  # the first of equals: unwarped
        return Heard(best[1], best[2], samples)

    def decode(self, raw: bytes, warp: float = 1.0) -> tuple[int, str, float]:
        """(path score in the decoder's log units, transcript, confidence) of 16-bit PCM bytes at one warp."""
        self.setup()
        d = self._decoder
        d.config["warp_params"] = f"{warp:g}"
        d.reinit_feat()  # this warp; and no feature state of earlier utterances: the same audio, the same transcript
        d.start_utt()
        d.process_raw(raw, full_utt=True)
        d.end_utt()
        hyp = d.hyp()
        if hyp is None:
            return d.get_logmath().get_zero(), "", 0.0
        return d.get_logmath().log(hyp.score), normalise(hyp.hypstr), self._confidence(d, hyp)

    @staticmethod
    def _confidence(decoder: Any, hyp: Any) -> float:
        """The lowest posterior probability of a word in the best path (0..1).

        One doubtful word ("bowl" or "ball") is what makes a command wrong, so the weakest
        word, not the sentence's product (which shrinks with length), is the confidence.
        """
        if not hyp.hypstr.strip():
            return 0.0
        posts = [float(s.prob) for s in decoder.seg() if not s.word.startswith(("<", "[", "++"))]
        return float(min(max(min(posts, default=0.0), 0.0), 1.0))

    def utterances(self, frames: Iterable[np.ndarray]) -> Iterator[Heard]:
        """Cut a stream into utterances with pocketsphinx's voice-activity Endpointer."""
        self.setup()
        yield from endpoint(frames, self.transcribe)


def endpoint(frames: Iterable[np.ndarray], transcribe: Any, window: float = 0.3, ratio: float = 0.9) -> Iterator[Heard]:
    """Feed any frames to pocketsphinx's Endpointer; each speech segment, transcribed, as it ends.

    Shared by every recogniser: whisper has no streaming form of its own.
    """
    ps = _pocketsphinx()
    ep = ps.Endpointer(window=window, ratio=ratio, sample_rate=SAMPLE_RATE)
    size = ep.frame_bytes // 2
    buffer = np.zeros(0, np.int16)
    segment: list[np.ndarray] = []
    start = 0.0

    def finish() -> Heard:
        audio = np.concatenate(segment)
        heard = transcribe(audio)
        return Heard(heard.text, heard.confidence, audio, start)

    for frame in frames:
        buffer = np.concatenate([buffer, np.asarray(frame, dtype=np.int16)])
        while len(buffer) >= size:
            chunk, buffer = buffer[:size], buffer[size:]
            was = ep.in_speech
            speech = ep.process(chunk.tobytes())
            if speech is not None:
                if not was:
                    start = float(ep.speech_start)
                    segment = []
                segment.append(np.frombuffer(speech, dtype=np.int16))
            if was and not ep.in_speech and segment:
                yield finish()
                segment = []
    if len(buffer):  # the last, partial frame (end_stream refuses an empty one)
        speech = ep.end_stream(buffer.tobytes())
        if speech is not None:
            segment.append(np.frombuffer(speech, dtype=np.int16))
    if segment:
        yield finish()
