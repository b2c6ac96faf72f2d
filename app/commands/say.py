"""`spatial-teach say "TEXT" [--out reply.wav]`: the robot's voice (espeak-ng), played or written."""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("text", metavar="TEXT", help="what to say")
    parser.add_argument("--out", metavar="FILE.wav", default=None, help="write 16 kHz mono WAV here instead of playing")


def run(args: argparse.Namespace) -> int:
    from agent.core.outputs import check_output
    from agent.core.paths import default_memory_path
    from voice.errors import SpeakerError
    from voice.espeak import EspeakSpeaker

    protect = [default_memory_path()]
    if args.out:
        check_output(args.out, "wav", protect)  # before espeak-ng is even looked for
    speaker = EspeakSpeaker()
    speaker.setup()
    if args.out:
        print(f"wrote {speaker.write(args.text, args.out, protect)}")
    else:
        try:
            speaker.speak(args.text)
        except SpeakerError as e:
            raise SpeakerError(f"{e}; use --out FILE.wav to write it instead") from None
    return 0
