"""`spatial-teach parse`: ground one utterance, or a JSON Lines batch (formats.md "Grounded command")."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, Iterable, Iterator


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("text", nargs="?", help="the utterance, e.g. \"put the cup to the right of the plate\"")
    parser.add_argument("--objects", default="", help="comma-separated names of the objects in the scene")
    parser.add_argument("--context-target", default=None, help="the previous command's target (what 'it' means)")
    parser.add_argument("--jsonl", default=None, metavar="FILE",
                        help="batch input, one request per line ('-' for stdin); one output line per input line")
    parser.add_argument("--model", type=Path, default=None, help="trained pipeline directory (default: packaged)")


def _requests(lines: Iterable[str], path: str) -> Iterator[tuple[str, str, list[str], str | None]]:
    """Batch requests from lines, streaming (stdin can be a live pipe); errors name the line."""
    from agent.core.errors import FormatError
    from agent.core.formats import parse_command_request

    for lineno, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            d: Any = json.loads(line)
        except json.JSONDecodeError as e:
            raise FormatError(f"not valid JSON: {e.msg} (column {e.colno})", path, lineno, None) from None
        try:
            yield parse_command_request(d)
        except FormatError as e:
            raise FormatError(e.reason, path, lineno, e.field) from None


def run(args: argparse.Namespace) -> int:
    from agent.core.errors import FormatError
    from agent.core.outcomes import outcome_to_dict
    from nlu.understander import SpacyUnderstander

    if (args.text is None) == (args.jsonl is None):
        raise FormatError("give either TEXT or --jsonl FILE")
    understander = SpacyUnderstander(model_path=args.model)
    understander.setup()
    out = sys.stdout
    if args.jsonl is None:
        objects = [o.strip() for o in args.objects.split(",") if o.strip()]
        outcome = understander.understand(args.text, objects, args.context_target)
        out.write(json.dumps(outcome_to_dict(outcome)) + "\n")
        return 0

    def answer(lines: Iterable[str], path: str, flush: bool) -> None:
        for cid, text, objects, ctx in _requests(lines, path):
            out.write(json.dumps(outcome_to_dict(understander.understand(text, objects, ctx), cid)) + "\n")
            if flush:  # a live pipe gets each answer as soon as it is made
                out.flush()

    if args.jsonl == "-":
        answer(sys.stdin, "<stdin>", flush=True)
        return 0
    try:
        with open(args.jsonl, encoding="utf-8") as fh:
            answer(fh, args.jsonl, flush=False)
    except OSError as e:
        raise FormatError(f"cannot read: {e.strerror}", args.jsonl) from None
    return 0
