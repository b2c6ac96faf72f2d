"""`spatial-teach parse`: ground one utterance, or a JSON Lines batch (formats.md "Grounded command").

In a batch every input line gets exactly one output line, in order: a malformed line (not
UTF-8, not JSON, not a request of formats.md) is answered with an error line naming its line
and field, and the batch goes on; the exit status is 2 if any line was malformed.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path
from typing import Any, BinaryIO


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("text", nargs="?", help="the utterance, e.g. \"put the cup to the right of the plate\"")
    parser.add_argument("--objects", default=None,
                        help="comma-separated names of the objects in the scene (default: every object of the catalogue)")
    parser.add_argument("--context-target", default=None, help="the previous command's target (what 'it' means)")
    parser.add_argument("--jsonl", default=None, metavar="FILE",
                        help="batch input, one request per line ('-' for stdin); one output line per input line")
    parser.add_argument("--model", type=Path, default=None, help="trained pipeline directory (default: packaged)")


_ID = re.compile(rb'"id"\s*:\s*"([A-Za-z0-9_.:-]{1,200})"')


def scene_objects(option: str | None) -> list[str]:
    """The objects an utterance is grounded against: those named, or, with no --objects, every
    object the robot knows by name (agent/core/catalogue.py), so that an utterance copied from
    the docs is not refused for naming an "unknown object"."""
    if option is None:
        from agent.core.catalogue import CATALOGUE

        return list(CATALOGUE)
    return [o.strip() for o in option.split(",") if o.strip()]


def malformed_line(error: Any, value: Any, raw: bytes) -> dict[str, Any]:
    """The output line answering an input line that is not a request (formats.md kind "error").

    It carries the line's id when one can be seen, even in a line that is not valid JSON.
    """
    rid = value.get("id") if isinstance(value, dict) else None
    if not isinstance(rid, str):
        m = _ID.search(raw[:10_000])
        rid = m.group(1).decode("ascii") if m else None
    return {"id": rid, "kind": "error", "error": "bad_request", "message": str(error)}


def run(args: argparse.Namespace) -> int:
    from agent.core.errors import FormatError
    from agent.core.formats import Where, iter_json_lines, parse_command_request
    from agent.core.outcomes import outcome_to_dict
    from nlu.understander import SpacyUnderstander

    if (args.text is None) == (args.jsonl is None):
        raise FormatError("give either TEXT or --jsonl FILE")
    source: BinaryIO | None = None
    if args.jsonl is not None and args.jsonl != "-":
        try:
            source = open(args.jsonl, "rb")  # opened before the pipeline loads: a wrong path fails at once
        except OSError as e:
            raise FormatError(f"cannot read: {e.strerror}", args.jsonl) from None
    understander = SpacyUnderstander(model_path=args.model)
    understander.setup()
    out = sys.stdout
    if args.jsonl is None:
        objects = scene_objects(args.objects)
        outcome = understander.understand(args.text, objects, args.context_target)
        out.write(json.dumps(outcome_to_dict(outcome)) + "\n")
        return 0

    path = "<stdin>" if source is None else args.jsonl
    lines = source if source is not None else sys.stdin.buffer
    flush = source is None  # a live pipe gets each answer as soon as it is made
    bad = 0
    seen: list[bytes] = []

    def remembered(source: Any) -> Any:  # the raw line, to find the id of a line that is not JSON
        for raw in source:
            seen[:] = [raw]
            yield raw

    try:
        for lineno, value in iter_json_lines(remembered(lines), path):
            try:
                if isinstance(value, FormatError):
                    raise value
                cid, text, objects, ctx = parse_command_request(value, Where(path, lineno))
                answer = outcome_to_dict(understander.understand(text, objects, ctx), cid)
            except FormatError as e:
                bad += 1
                answer = malformed_line(e, value, seen[0] if seen else b"")
            out.write(json.dumps(answer) + "\n")
            if flush:
                out.flush()
    finally:
        if source is not None:
            source.close()
    if bad:
        print(f"spatial-teach: {bad} malformed line{'s' if bad != 1 else ''} in {path} answered with an error line",
              file=sys.stderr)
        return 2
    return 0
