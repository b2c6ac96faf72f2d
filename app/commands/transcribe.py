"""`spatial-teach transcribe FILE.wav`: what the robot hears in a recording, one line per utterance.

A long recording is cut into utterances by the endpointer. With --parse, each transcript is
also grounded by the NLU (formats.md "Grounded command", one JSON line each) against --objects,
which the recogniser is told as the scene too (unless --no-scene).
"""

from __future__ import annotations

import argparse
import json


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from app.commands._voice_options import add_asr_argument

    parser.add_argument("wav", metavar="FILE.wav", help="a WAV recording (any rate; mixed down to 16 kHz mono)")
    add_asr_argument(parser)
    parser.add_argument("--whole", action="store_true", help="treat the file as one utterance (no endpointing)")
    parser.add_argument("--parse", action="store_true", help="also ground each transcript with the NLU (JSON lines)")
    parser.add_argument("--objects", default="plate,cup,bowl,milk,cereal box,spoon,juice",
                        help="comma-separated object names in the scene (default: the breakfast scene): the "
                             "recogniser prefers them (whisper), and --parse grounds against them")
    parser.add_argument("--no-scene", action="store_true", help="do not tell the recogniser the scene's objects")


def run(args: argparse.Namespace) -> int:
    from voice import open_transcriber, read_wav
    from voice.audio import LEAD, stream_frames

    from agent.core.ports import tell_scene

    pcm = read_wav(args.wav)
    objects = [o.strip() for o in args.objects.split(",") if o.strip()]
    transcriber = open_transcriber(args.asr)
    if not args.no_scene:
        tell_scene(transcriber, objects)
    heard = [transcriber.transcribe(pcm)] if args.whole else list(transcriber.utterances(stream_frames(pcm)))
    understander = None
    if args.parse:
        from nlu import SpacyUnderstander

        understander = SpacyUnderstander()
        understander.setup()
    for h in heard:
        if understander is None:
            print(f"{max(h.start - LEAD, 0):7.2f}s  {h.confidence:.2f}  {h.text}")
        else:
            from agent.core.outcomes import outcome_to_dict

            line = {"start": round(max(h.start - LEAD, 0), 2), "text": h.text, "confidence": round(h.confidence, 3),
                    "outcome": outcome_to_dict(understander.understand(h.text, objects))}
            print(json.dumps(line))
    if not heard:
        print("(no speech heard)")
    return 0
