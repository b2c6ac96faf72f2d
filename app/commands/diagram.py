"""`spatial-teach diagram`: write the dialogue state machine (agent.dialogue.manager.TRANSITIONS) as mermaid.

Writes docs/dialogue.mmd and refreshes the copy embedded in docs/dialogue.md (between the
`<!-- diagram:begin -->` and `<!-- diagram:end -->` markers), so the docs never drift from the table.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

BEGIN, END = "<!-- diagram:begin -->", "<!-- diagram:end -->"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", metavar="PATH", default="docs/dialogue.mmd",
                        help="output file, '-' for stdout (default: docs/dialogue.mmd)")
    parser.add_argument("--doc", metavar="PATH", default="docs/dialogue.md",
                        help="Markdown file whose embedded diagram is refreshed, if it exists (default: docs/dialogue.md)")


def embed(markdown: str, diagram: str) -> str:
    """`markdown` with the mermaid block between the markers replaced by `diagram`."""
    block = f"{BEGIN}\n```mermaid\n{diagram.rstrip()}\n```\n{END}"
    return re.sub(re.escape(BEGIN) + r".*?" + re.escape(END), lambda _: block, markdown, flags=re.S)


def run(args: argparse.Namespace) -> int:
    from agent.core.outputs import OutputError, check_output, write_atomically
    from agent.core.paths import default_memory_path
    from agent.dialogue.manager import mermaid

    text = mermaid().rstrip("\n") + "\n"
    if args.out == "-":
        print(text, end="")
        return 0
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_atomically(check_output(out, "text", protect=[default_memory_path()]), lambda fh: fh.write(text))
    print(f"wrote {out}")
    doc = Path(args.doc)
    try:
        md = doc.read_text(encoding="utf-8") if doc.is_file() else ""
    except (OSError, UnicodeDecodeError):
        raise OutputError(f"cannot refresh the diagram in {doc}: it is not readable UTF-8 text") from None
    if BEGIN in md:
        new = embed(md, text)
        if new != md:
            write_atomically(check_output(doc, "text", protect=[default_memory_path()]), lambda fh: fh.write(new))
            print(f"updated the diagram in {doc}")
    return 0
