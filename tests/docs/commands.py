"""The commands a reader of README.md and docs/*.md would copy, found in the markdown itself.

A command is a line of a ```bash block (a line ending in `\\` goes on in the next one), or an
inline code span that starts with a program (`spatial-teach ...`, `.venv/bin/...`, `printf ...`)
and has at least two words. Lines of `# ...` right after a block's command are its output, as the
doc shows it. Usage synopses are not commands: a span or line with a placeholder (`FILE`,
`SCRIPT`, `N`), an optional part (`[--seed N]`), alternatives (`default|paper`), `<...>` or `…`.

A command that a test cannot run is marked in the doc by an HTML comment before it:
`<!-- not tested: REASON -->` marks the commands after it up to the next blank line, or to the end
of a block that starts before one; `<!-- not tested "WORDS": REASON -->` only those containing
WORDS. Of two markers, the nearer one before a command counts. A marker that marks nothing is an
error, so that stale markers do not pile up.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

PROGRAMS = frozenset({"spatial-teach", "rerun", "python", "python3", "pip", "pytest", "sudo", "apt-get", "env", "time",
                      "ssh", "printf", "xvfb-run", "chromium"})
PROJECT_SCRIPT = re.compile(r"^(\./)?(benchmarks|scripts)/\w+\.py$")
"""A script of the project's own named by its path, which a reader runs with the venv's python."""
FENCE = re.compile(r"^\s*(```+|~~~+)\s*([\w+-]*)")
SHELL = frozenset({"bash", "sh", "shell", "console"})
SPAN = re.compile(r"(`+)(?!`)(.+?)(?<!`)\1(?!`)")
MARKER = re.compile(r"<!--\s*not tested(?:\s+\"(?P<words>[^\"]+)\")?\s*:\s*(?P<reason>.+?)\s*-->")
ASSIGNMENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*=\S*$")
PLACEHOLDERS = ("FILE", "DIR", "SCRIPT", "NAME", "PATH", "N", "ID", "OBJECT", "X", "Y", "Z", "TEXT", "RAW", "OTHER",
                "DEVICE", "URL", "PORT", "SEED")
PLACEHOLDER = re.compile(rf"\b(?:{'|'.join(PLACEHOLDERS)})\b(?![=/-])")
NOTATION = re.compile(r"\[[^\]]*\]|<[^<>|]*>|…|\.\.\.|(?<=[\w\]])\|(?=[\w\[])")
"""Usage notation outside quotes: optional parts, <...>, ellipses, a|b (a pipe has spaces around it)."""
QUOTED = re.compile(r"'[^']*'|\"[^\"]*\"")
COMMENT = re.compile(r"\s#\s.*$")


@dataclass(frozen=True)
class Command:
    doc: str
    line: int
    text: str
    inline: bool
    output: tuple[str, ...] = ()
    """The lines the doc shows as its output (`# ...` after it in the block)."""
    block: int | None = None
    """Commands of one block share a number: they run in order, in one directory."""
    skip: str | None = None
    """Why a test does not run it (the doc's marker), or None."""

    @property
    def where(self) -> str:
        return f"{self.doc}:{self.line}: {self.text}"


@dataclass
class _Marker:
    line: int
    words: str | None
    reason: str
    used: bool = False


@dataclass
class Found:
    commands: list[Command] = field(default_factory=list)
    synopses: list[Command] = field(default_factory=list)
    unused_markers: list[str] = field(default_factory=list)


def is_synopsis(text: str) -> bool:
    """Usage notation, not a command to copy as it is ("spatial-teach run SCRIPT [-q]")."""
    command = COMMENT.sub("", text)
    return bool(PLACEHOLDER.search(command) or NOTATION.search(COMMENT.sub("", QUOTED.sub("''", text))))


def program(text: str) -> str | None:
    """The program a command line calls (after VAR=value assignments), if it is one of ours."""
    words = text.split()
    while words and ASSIGNMENT.match(words[0]):
        words = words[1:]
    if words and PROJECT_SCRIPT.match(words[0]):
        return words[0]  # `benchmarks/bench_plan.py --learner paper`, as prose names a benchmark run
    name = words[0].rsplit("/", 1)[-1] if words else ""
    return name if name in PROGRAMS else None


def _logical_lines(lines: list[tuple[int, str]]) -> list[tuple[int, str]]:
    """Lines ending in a backslash joined with the next one, as the shell reads them."""
    out: list[tuple[int, str]] = []
    pending: tuple[int, str] | None = None
    for number, text in lines:
        if pending is not None:
            number, text = pending[0], pending[1] + " " + text.strip()
        if text.rstrip().endswith("\\"):
            pending = (number, text.rstrip()[:-1].rstrip())
        else:
            pending = None
            out.append((number, text))
    if pending is not None:
        out.append(pending)
    return out


class _Reader:
    def __init__(self, doc: str) -> None:
        self.doc = doc
        self.found = Found()
        self.markers: list[_Marker] = []
        self.blocks = 0

    def mark(self, line: int, words: str | None, reason: str) -> None:
        self.markers.append(_Marker(line, words, reason))

    def close_scope(self) -> None:
        self.found.unused_markers += [f"{self.doc}:{m.line}: the marker 'not tested: {m.reason}' marks no command"
                                      for m in self.markers if not m.used]
        self.markers.clear()

    def add(self, line: int, text: str, inline: bool, output: tuple[str, ...] = (), block: int | None = None) -> None:
        skip = None
        for m in reversed(self.markers):  # the nearest marker before a command says why
            if m.words is None or m.words in text:
                m.used, skip = True, m.reason
                break
        command = Command(self.doc, line, text, inline, output, block, skip)
        (self.found.synopses if is_synopsis(text) else self.found.commands).append(command)

    def block(self, lines: list[tuple[int, str]]) -> None:
        self.blocks += 1
        entries = _logical_lines(lines)
        for i, (line, text) in enumerate(entries):
            if not text.strip() or text.lstrip().startswith("#"):
                continue
            output = []
            for _, after in entries[i + 1:]:
                if not after.lstrip().startswith("# "):
                    break
                output.append(after.lstrip()[2:])
            self.add(line, text.strip(), False, tuple(output), self.blocks)

    def paragraph(self, lines: list[tuple[int, str]]) -> None:
        """The inline commands and markers of one paragraph (a code span may run over a line break)."""
        text = " ".join(t for _, t in lines)
        starts, at = [], 0
        for number, t in lines:
            starts.append((at, number))
            at += len(t) + 1

        def line_of(offset: int) -> int:
            return max((s for s in starts if s[0] <= offset), key=lambda s: s[0])[1]

        spans = list(SPAN.finditer(text))
        quoted = [(m.start(), m.end()) for m in spans]  # a marker shown as code is no marker
        events = [(m.start(), "marker", m) for m in MARKER.finditer(text)
                  if not any(a <= m.start() < b for a, b in quoted)] + [(m.start(), "span", m) for m in spans]
        for offset, kind, m in sorted(events, key=lambda e: e[0]):
            if kind == "marker":
                self.mark(line_of(offset), m.group("words"), m.group("reason"))
            else:
                span = " ".join(m.group(2).split())
                if len(span.split()) >= 2 and program(span) is not None:
                    self.add(line_of(offset), span, True)


def find_commands(path: Path, root: Path) -> Found:
    """Every command and synopsis of one markdown file, each with the marker that applies to it."""
    reader = _Reader(path.relative_to(root).as_posix())
    fence: str | None = None  # the open block's fence, or None in prose
    shell = False
    lines: list[tuple[int, str]] = []  # the open block's lines
    paragraph: list[tuple[int, str]] = []
    for number, text in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        match = FENCE.match(text)
        if fence is not None:
            if match and match.group(1).startswith(fence) and not match.group(2):
                if shell:
                    reader.block(lines)
                fence, lines = None, []
                reader.close_scope()
            elif shell:
                lines.append((number, text))
            continue
        if match or not text.strip():
            reader.paragraph(paragraph)
            paragraph = []
        if match:  # a marker's scope goes on into a block that starts right after it
            fence, shell = match.group(1), match.group(2) in SHELL
        elif not text.strip():
            reader.close_scope()
        else:
            paragraph.append((number, text))
    reader.paragraph(paragraph)
    reader.close_scope()
    return reader.found
