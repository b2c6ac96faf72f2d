"""`spatial-teach nlu` (not built yet)."""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    pass


def run(args: argparse.Namespace) -> int:
    print("spatial-teach nlu: not built yet")
    return 1
