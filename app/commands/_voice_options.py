"""Command-line options of the voice commands (chat --listen, transcribe)."""

from __future__ import annotations

import argparse

ENGINES = ("pocketsphinx", "whisper")
"""voice.ENGINES, repeated so that --help does not import the voice adapter."""


def add_asr_argument(parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    parser.add_argument("--asr", choices=ENGINES, default="pocketsphinx",
                        help="speech recogniser (default: pocketsphinx; whisper needs the 'whisper' extra)")
