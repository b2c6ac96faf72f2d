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
    from agent.dialogue.manager import mermaid

    text = mermaid().rstrip("\n") + "\n"
    if args.out == "-":
        print(text, end="")
        return 0
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text, encoding="utf-8")
    print(f"wrote {out}")
    doc = Path(args.doc)
    if doc.exists() and BEGIN in (md := doc.read_text(encoding="utf-8")):
        new = embed(md, text)
        if new != md:
            doc.write_text(new, encoding="utf-8")
            print(f"updated the diagram in {doc}")
    return 0
