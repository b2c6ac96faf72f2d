"""The type checker and the linter pass on the source, with the settings in pyproject.toml.

They run in the test suite so that the README's one test command is also the CI's static check.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", *args], cwd=ROOT, capture_output=True, text=True, timeout=600)


def test_ruff_finds_no_defects() -> None:
    done = run("ruff", "check", "--no-fix", ".")
    assert done.returncode == 0, f"ruff check . failed:\n{done.stdout}{done.stderr}"


@pytest.mark.slow
def test_mypy_passes_strict_on_agent_and_checked_elsewhere() -> None:
    done = run("mypy")
    assert done.returncode == 0, f"mypy (config: pyproject.toml) failed:\n{done.stdout}{done.stderr}"


# --- one door for writes (issue 29, class 1) ---------------------------------------------------

import ast  # noqa: E402

DOOR = "agent/core/outputs.py"
SCANNED = ("agent", "app", "sim", "nlu", "voice", "recorder", "scripts", "benchmarks")
WRITING_METHODS = frozenset({"write_text", "write_bytes", "savefig", "to_parquet", "to_csv", "to_json", "to_disk",
                             "to_pickle", "save", "savez", "savez_compressed", "savetxt", "touch", "unlink", "rmdir",
                             "symlink_to", "hardlink_to", "FileSink", "truncate"})
WRITING_FUNCTIONS = {"os": {"replace", "rename", "renames", "remove", "unlink", "rmdir", "removedirs", "truncate", "link",
                            "symlink", "open", "mkfifo"},
                     "shutil": {"rmtree", "copytree", "move", "copy", "copy2", "copyfile"}}
DOOR_WRITERS = frozenset({"write_atomically", "write_binary_atomically"})
"""A writing call inside a lambda handed to these writes into the door's own temporary file."""
ALLOWED = {
    ("recorder/recording.py", "save"): "rerun streams the recording into the file itself; the path was claimed first "
                                       "(checked, opened without following a link, locked) by outputs.claim_stream",
    ("recorder/recording.py", "FileSink"): "the same recording, also streamed to a viewer (chat --serve): claimed first",
    ("agent/core/audio.py", "open"): "wave.open on an in-memory buffer (io.BytesIO): the bytes go through the door",
    ("nlu/worker.py", "fdopen"): "the worker's answers: a duplicate of its stdout descriptor (a pipe), not a file",
    ("benchmarks/bench_sweep.py", "open"): "the Ray head's log in the benchmark's own scratch folder (mkdtemp)",
    ("benchmarks/bench_sweep.py", "rmtree"): "removes the benchmark's own scratch folder (mkdtemp) at the end",
    ("benchmarks/bench_outputs.py", "open"): "the direct write the door is measured against, in a temporary folder",
    ("nlu/train.py", "to_disk"): "spaCy writes the NER and the kind classifier, assembled, into training's own "
                                 "temporary folder (tempfile); the folder is installed through replace_folder",
}
"""What cannot go through the door, each with the reason: one call each; nothing else may write a file."""


def _writes_mode(node: ast.Call) -> bool:
    """open(PATH, MODE) / Path.open(MODE) / os.fdopen(FD, MODE) for writing (or with a mode that is not a literal)."""
    args = list(node.args[:2]) + [k.value for k in node.keywords if k.arg == "mode"]
    modes = [a.value for a in args if isinstance(a, ast.Constant) and isinstance(a.value, str)
             and a.value and set(a.value) <= set("rwxabtU+")]
    given = any(k.arg == "mode" for k in node.keywords) or len(node.args) >= 2
    if not modes:
        return given and not any(isinstance(a, ast.Constant) for a in args[1:])
    return any(set(m) & set("wax+") for m in modes)


def _writing_name(node: ast.Call) -> str | None:
    f = node.func
    if node.args and ast.unparse(node.args[0]) == "os.devnull":
        return None  # silencing a stream, not writing a file
    if isinstance(f, ast.Name):
        return "open" if f.id == "open" and _writes_mode(node) else ("FileSink" if f.id == "FileSink" else None)
    if not isinstance(f, ast.Attribute):
        return None
    owner = f.value.id if isinstance(f.value, ast.Name) else None
    if f.attr in ("open", "fdopen") and owner != "os":
        return "open" if _writes_mode(node) else None
    if owner in WRITING_FUNCTIONS:
        return f.attr if f.attr in WRITING_FUNCTIONS[owner] or (f.attr == "fdopen" and _writes_mode(node)) else None
    if f.attr in ("replace", "rename") and len(node.args) == 1 and not node.keywords \
            and not isinstance(node.args[0], ast.Constant):
        return f.attr  # Path.replace(target) / Path.rename(target); str.replace takes two
    return f.attr if f.attr in WRITING_METHODS else None


def direct_writes(source: str) -> list[tuple[int, str]]:
    """(line, call) of every file write in `source` that does not go through the door."""
    tree = ast.parse(source)
    inside_door: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            name = node.func.attr if isinstance(node.func, ast.Attribute) else getattr(node.func, "id", None)
            if name in DOOR_WRITERS:
                for arg in node.args[1:]:
                    if isinstance(arg, ast.Lambda):
                        inside_door.update(id(n) for n in ast.walk(arg.body))
    return [(node.lineno, name) for node in ast.walk(tree)
            if isinstance(node, ast.Call) and id(node) not in inside_door and (name := _writing_name(node))]


def test_the_scan_finds_each_kind_of_direct_write() -> None:
    source = "\n".join([
        "open(p, 'w')", "open(p, mode='ab')", "p.open('w')", "os.fdopen(fd, 'wb')", "p.write_text(t)",
        "p.write_bytes(b)", "fig.savefig(p)", "df.to_parquet(p)", "shutil.rmtree(d)", "shutil.copytree(a, b)",
        "os.replace(a, b)", "os.unlink(p)", "p.unlink()", "tmp.replace(p)", "im.save(p)", "rec.save(p)",
        "rr.FileSink(p)", "np.savez(f, x=1)",
    ])
    assert [line for line, _ in direct_writes(source)] == list(range(1, len(source.splitlines()) + 1))


def test_the_scan_lets_reading_and_writes_through_the_door_pass() -> None:
    source = "\n".join([
        "open(p)", "open(p, 'rb')", "p.open()", "s.replace('a', 'b')", "d.rename(columns={})", "Image.open(p)",
        "write_binary_atomically(p, lambda fh: fig.savefig(fh, format='png'))",
        "write_atomically(p, lambda fh: fh.write(text))",
    ])
    assert direct_writes(source) == []


def test_no_file_is_written_outside_the_output_door() -> None:
    found = []
    used: set[tuple[str, str]] = set()
    for package in SCANNED:
        for path in sorted((ROOT / package).rglob("*.py")):
            rel = path.relative_to(ROOT).as_posix()
            if rel == DOOR:
                continue
            for line, name in direct_writes(path.read_text(encoding="utf-8")):
                if (rel, name) in ALLOWED and (rel, name) not in used:
                    used.add((rel, name))
                else:
                    found.append(f"{rel}:{line}: {name}")
    assert not found, ("these write files without agent.core.outputs (check_output, then write_atomically or "
                       "write_binary_atomically; claim_stream, replace_folder):\n" + "\n".join(found))
    assert used == set(ALLOWED), f"allow-list entries no longer needed: {sorted(set(ALLOWED) - used)}"
