"""The recognisers by name, built lazily (`--asr pocketsphinx|whisper`)."""

from __future__ import annotations

from agent.core.ports import Transcriber

ENGINES = ("pocketsphinx", "whisper")
DEFAULT_ENGINE = "pocketsphinx"


def open_transcriber(name: str = DEFAULT_ENGINE) -> Transcriber:
    """A set-up Transcriber; VoiceModelError (one sentence) if its extra is not installed."""
    if name == "pocketsphinx":
        from voice.sphinx import PocketsphinxTranscriber

        t: Transcriber = PocketsphinxTranscriber()
    elif name == "whisper":
        from voice.whisper import WhisperTranscriber

        t = WhisperTranscriber()
    else:
        raise ValueError(f"unknown speech recogniser {name!r} (expected one of {', '.join(ENGINES)})")
    t.setup()
    return t
