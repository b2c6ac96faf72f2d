"""`spatial-teach say "TEXT" [--out reply.wav]`: the robot's voice (espeak-ng), played or written."""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("text", metavar="TEXT", help="what to say")
    parser.add_argument("--out", metavar="FILE.wav", default=None, help="write 16 kHz mono WAV here instead of playing")


def run(args: argparse.Namespace) -> int:
    from voice.errors import SpeakerError
    from voice.espeak import EspeakSpeaker

    speaker = EspeakSpeaker()
    speaker.setup()
    if args.out:
        print(f"wrote {speaker.write(args.text, args.out)}")
    else:
        try:
            speaker.speak(args.text)
        except SpeakerError as e:
            raise SpeakerError(f"{e}; use --out FILE.wav to write it instead") from None
    return 0
