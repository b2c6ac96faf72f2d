"""Voice for `spatial-teach chat`: --listen FILE.wav|mic[:DEVICE], --asr, --speak, --speak-to DIR (issue 13).

Heard utterances and typed lines arrive on one queue, each from its own thread, so a person
can speak and still type `/move` lines alongside; every heard utterance is printed as
`you (heard): ...` and handled as if typed, except that a command is read back first.

A recording ends; a microphone does not. A chat that listens to one ends with /quit, Ctrl-C,
SIGTERM, or (on a terminal) Ctrl-D; piped typed input may end and the microphone goes on.
"""

from __future__ import annotations

import argparse
import queue
import sys
import threading
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Iterable, Iterator

from app.commands._voice_options import add_asr_argument

if TYPE_CHECKING:
    from agent.core.ports import Heard


def add_voice_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("voice (needs the 'speech' extra; docs/speech.md)")
    group.add_argument("--listen", metavar="FILE.wav|mic[:DEVICE]", default=None,
                       help="hear the person: a recording (cut into utterances), or the microphone "
                            "(the default input device, or DEVICE: a PortAudio device name or index)")
    add_asr_argument(group)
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
    microphone: Any = None
    """The open sound input device of `--listen mic`, capturing from setup() until close()."""
    errors: list[str] = field(default_factory=list)

    @property
    def listens_to_microphone(self) -> bool:
        listen = self.args.listen
        return listen is not None and (listen == "mic" or listen.startswith("mic:"))

    def setup(self) -> None:
        if self.listens_to_microphone:  # first: no device is said at once; from now on, speech is kept
            from voice.microphone import Microphone

            device = self.args.listen.partition(":")[2] or None
            self.microphone = Microphone(device).open()
        if self.args.listen is not None:
            from voice import open_transcriber

            self.transcriber = open_transcriber(self.args.asr)
        if self.args.speak or self.args.speak_to:
            from voice.espeak import EspeakSpeaker

            self.speaker = EspeakSpeaker(out_dir=self.args.speak_to)
            self.speaker.setup()
        if self.args.speak:  # a player that is not installed never will be: said before the chat starts
            from voice.errors import SpeakerError
            from voice.espeak import player

            try:
                player()
            except SpeakerError as e:
                raise SpeakerError(f"{e}; use --speak-to DIR to write the replies instead") from None

    def hear_scene(self, world: Any) -> None:
        """Tell the recogniser the objects on `world`'s table (if it listens to them: agent.core.ports.HearsScene).

        The chat calls this before it listens and after every turn, so each utterance is
        transcribed knowing the scene as the last turn left it (utterances are transcribed on
        their own thread while the chat handles the one before). Without a recogniser the
        world is not even observed.
        """
        if self.transcriber is not None:
            from agent.core.ports import tell_scene

            tell_scene(self.transcriber, world.observe().names)

    def reply(self, text: str) -> None:
        """Say a robot reply (if speaking) and record its audio.

        A reply that cannot be played (no sound device, or it went away) is said once on stderr;
        the chat goes on with its replies printed only, in the middle of a turn as anywhere.
        """
        if self.speaker is None:
            return
        from agent.core.outputs import OutputError
        from voice.errors import SpeakerError

        try:
            pcm = self.speaker.speak(text)
        except (SpeakerError, OutputError) as e:  # OutputError: --speak-to's disk is full, its folder gone
            self.speaker = None
            print(f"spatial-teach: {e}, so the robot's replies are only printed from now on "
                  "(--speak-to DIR writes them as WAV files instead)", file=sys.stderr, flush=True)
            return
        if self.recorder is not None:
            self.recorder.log_audio("robot", text, pcm)

    def heard(self) -> Iterator[Heard]:
        from voice.audio import read_wav, stream_frames

        frames: Iterable[Any]
        if self.microphone is not None:
            frames = self.microphone.frames()
        else:
            frames = stream_frames(read_wav(self.args.listen))
        yield from self.transcriber.utterances(frames)

    def close(self) -> None:
        """Stop listening (the microphone's stream is closed, its thread ends)."""
        if self.microphone is not None:
            self.microphone.close()


WAKE = 0.25
"""Seconds the chat waits for a line at most before it looks again. A process's signal (Ctrl-C,
SIGTERM) may be delivered to any of its threads (PortAudio's, the sound server client's, BLAS's);
a wait without a timeout in the main thread would then never return to run its handler."""


def merged(lines: Iterable[str], heard: Iterable[Heard] | None, *, typing_ends: bool = False) -> Iterator[str | Heard]:
    """Typed lines and heard utterances in the order they arrive.

    Ends when both sources have, or, with `typing_ends`, when the typed lines end.
    """
    if heard is None:
        yield from lines
        return
    q: queue.Queue[Any] = queue.Queue()
    heard_done, typed_done = object(), object()

    def pump(source: Iterable[Any], daemon_note: Callable[[BaseException], None], end: object) -> None:
        try:
            for item in source:
                q.put(item)
        except BaseException as e:  # a microphone that stopped: the main loop raises it
            daemon_note(e)
        finally:
            q.put(end)

    failures: list[BaseException] = []
    threading.Thread(target=pump, args=(heard, failures.append, heard_done), daemon=True).start()
    threading.Thread(target=pump, args=(lines, failures.append, typed_done), daemon=True).start()
    open_sources = 2
    while open_sources:
        try:
            item = q.get(timeout=WAKE)
        except queue.Empty:
            continue
        if item is heard_done or item is typed_done:
            open_sources -= 1
            if failures:
                raise failures.pop()
            if item is typed_done and typing_ends:
                return
            continue
        yield item
