"""Voice for `spatial-teach chat`: --listen FILE.wav|mic, --asr, --speak, --speak-to DIR (issue 13).

Heard utterances and typed lines arrive on one queue, each from its own thread, so a person
can speak and still type `/move` lines alongside; every heard utterance is printed as
`you (heard): ...` and handled as if typed, except that a command is read back first.
"""

from __future__ import annotations

import argparse
import queue
import threading
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Iterable, Iterator

from agent.commands._voice_options import add_asr_argument

if TYPE_CHECKING:
    from agent.core.ports import Heard


def add_voice_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("voice (needs the 'speech' extra; docs/speech.md)")
    group.add_argument("--listen", metavar="FILE.wav|mic", default=None,
                       help="hear the person: a recording (cut into utterances) or the microphone")
    add_asr_argument(group)  # type: ignore[arg-type]
    out = group.add_mutually_exclusive_group()
    out.add_argument("--speak", action="store_true", help="say the robot's replies aloud (espeak-ng)")
    out.add_argument("--speak-to", metavar="DIR", default=None, help="write each reply as DIR/NNN.wav")


@dataclass
class Voice:
    """The chat's ears and mouth, built from the command line; both optional."""

    args: argparse.Namespace
    transcriber: Any = None
    speaker: Any = None
    recorder: Any = None
    """The session's recorder, once the session is open: replies' audio goes there."""
    errors: list[str] = field(default_factory=list)

    def setup(self) -> None:
        if self.args.listen is not None:
            from voice import open_transcriber

            self.transcriber = open_transcriber(self.args.asr)
        if self.args.speak or self.args.speak_to:
            from voice.espeak import EspeakSpeaker

            self.speaker = EspeakSpeaker(out_dir=self.args.speak_to)
            self.speaker.setup()

    def reply(self, text: str) -> None:
        """Say a robot reply (if speaking) and record its audio."""
        if self.speaker is None:
            return
        pcm = self.speaker.speak(text)
        if self.recorder is not None:
            self.recorder.log_audio("robot", text, pcm)

    def heard(self) -> Iterator[Heard]:
        from voice.audio import read_wav, stream_frames
        from voice.microphone import microphone_frames

        frames: Iterable[Any]
        if self.args.listen == "mic":
            frames = microphone_frames()
        else:
            frames = stream_frames(read_wav(self.args.listen))
        yield from self.transcriber.utterances(frames)


def merged(lines: Iterable[str], heard: Iterable[Heard] | None) -> Iterator[str | Heard]:
    """Typed lines and heard utterances in the order they arrive; ends when both sources have."""
    if heard is None:
        yield from lines
        return
    q: queue.Queue[Any] = queue.Queue()
    done = object()

    def pump(source: Iterable[Any], daemon_note: Callable[[BaseException], None]) -> None:
        try:
            for item in source:
                q.put(item)
        except BaseException as e:  # a missing microphone: the main loop raises it
            daemon_note(e)
        finally:
            q.put(done)

    failures: list[BaseException] = []
    threading.Thread(target=pump, args=(heard, failures.append), daemon=True).start()
    threading.Thread(target=pump, args=(lines, failures.append), daemon=True).start()
    open_sources = 2
    while open_sources:
        item = q.get()
        if item is done:
            open_sources -= 1
            if failures:
                raise failures.pop()
            continue
        yield item
