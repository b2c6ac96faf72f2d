"""The architecture's import rules (docs/architecture.md, "Boundaries"), checked on the source."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("agent", "app", "nlu", "recorder", "sim", "voice")


def imported_roots(path: Path) -> set[str]:
    """Every module a file imports, at any depth (lazy imports included), by its absolute name.

    Relative imports are resolved against the file's package, and `from agent import dialogue`
    counts as importing `agent.dialogue`, so neither slips past the rules below.
    """
    package = list(path.relative_to(ROOT).with_suffix("").parts[:-1])
    roots: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            roots |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            module = ".".join([*base, *([node.module] if node.module else [])])
            if not module:
                continue
            roots.add(module)
            roots |= {f"{module}.{a.name}" for a in node.names if _is_module(f"{module}.{a.name}")}
    return roots


def _is_module(name: str) -> bool:
    """Is `name` one of the project's modules or packages (not a value such as agent.__version__)?"""
    where = ROOT.joinpath(*name.split("."))
    return where.with_suffix(".py").is_file() or (where / "__init__.py").is_file()


def sources() -> list[Path]:
    return sorted(p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py"))


def rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


# Each third-party library lives in one place.
HOMES = {
    "spacy": ("nlu/",),
    "pybullet": ("sim/",),
    "pybullet_data": ("sim/",),
    "pybullet_utils": ("sim/",),
    "rerun": ("recorder/recording.py",),
    "transitions": ("agent/dialogue/manager.py",),
    "matplotlib": ("app/plots.py",),
    "jsonschema": ("agent/core/formats.py",),
    "pocketsphinx": ("voice/",),
    "faster_whisper": ("voice/",),
    "sounddevice": ("voice/microphone.py",),
    "ray": ("app/sweep_ray.py",),
    "pandas": ("app/commands/sweep.py",),
}


@pytest.mark.parametrize("library", sorted(HOMES))
def test_each_third_party_library_is_used_in_one_place(library):
    users = [rel(p) for p in sources()
             if any(m == library or m.startswith(library + ".") for m in imported_roots(p))]
    strays = [u for u in users if not u.startswith(HOMES[library])]
    assert not strays, f"{library} imported outside {HOMES[library]}: {strays}"


def agent_packages(path: Path) -> set[str]:
    """The agent sub-packages a file imports ("core", "model", ...; "" for agent itself)."""
    found = set()
    for m in imported_roots(path):
        if m == "agent":
            found.add("")
        elif m.startswith("agent."):
            found.add(m.split(".")[1])
    return found


# Which agent sub-packages each may import (besides itself and the package root's value re-exports).
MAY_IMPORT = {
    "core": {""},
    "model": {"", "core"},
    "memory": {"", "core", "model"},
    "dialogue": {"", "core", "model", "memory"},
    "evaluation": {"", "core", "model", "memory"},
}


@pytest.mark.parametrize("package", sorted(MAY_IMPORT))
def test_each_agent_package_imports_only_the_layers_below_it(package):
    strays = [(rel(p), sorted(agent_packages(p) - MAY_IMPORT[package] - {package}))
              for p in (ROOT / "agent" / package).rglob("*.py")
              if agent_packages(p) - MAY_IMPORT[package] - {package}]
    assert not strays, f"agent/{package} may import only {sorted(MAY_IMPORT[package])}: {strays}"


ADAPTERS = ("nlu", "recorder", "sim", "voice")


def test_the_domain_imports_no_adapter_and_not_the_composition_root():
    """agent/ is the bottom floor: no arrow runs from it up to an adapter or to app/."""
    strays = [(rel(p), m) for p in (ROOT / "agent").rglob("*.py") for m in imported_roots(p)
              if any(m == a or m.startswith(a + ".") for a in (*ADAPTERS, "app"))]
    assert not strays, f"agent/ imports adapters or app/: {strays}"


def test_only_the_composition_root_imports_the_adapters():
    strays = []
    for p in sources():
        r = rel(p)
        if r.startswith(tuple(f"{a}/" for a in ADAPTERS)) or r.startswith("app/"):
            continue
        bad = [m for m in imported_roots(p) if any(m == a or m.startswith(a + ".") for a in ADAPTERS)]
        if bad:
            strays.append((r, bad))
    assert not strays


def test_nothing_imports_the_composition_root():
    strays = [(rel(p), m) for p in sources() if not rel(p).startswith("app/")
              for m in imported_roots(p) if m == "app" or m.startswith("app.")]
    assert not strays


@pytest.mark.parametrize("package", ["nlu", "recorder", "sim", "voice"])
def test_adapters_import_only_agent_core(package):
    strays = [(rel(p), m) for p in (ROOT / package).rglob("*.py") for m in imported_roots(p)
              if m.startswith("agent") and m != "agent" and not m.startswith("agent.core")]
    assert not strays


@pytest.mark.parametrize("package, other", [("nlu", "sim"), ("sim", "nlu")])
def test_nlu_and_sim_never_import_each_other(package, other):
    strays = [rel(p) for p in (ROOT / package).rglob("*.py")
              if any(m == other or m.startswith(other + ".") for m in imported_roots(p))]
    assert not strays


@pytest.mark.parametrize("package", ["nlu", "sim"])
def test_voice_and_the_other_adapters_never_import_each_other(package):
    strays = [rel(p) for p in (ROOT / "voice").rglob("*.py")
              if any(m == package or m.startswith(package + ".") for m in imported_roots(p))]
    strays += [rel(p) for p in (ROOT / package).rglob("*.py")
               if any(m == "voice" or m.startswith("voice.") for m in imported_roots(p))]
    assert not strays


def test_piper_is_never_imported_by_the_package():
    """piper (GPL-3) only makes test fixtures, in its own environment (tests/data/speech/synthesise.py)."""
    assert not [rel(p) for p in sources() if any(m == "piper" or m.startswith("piper.") for m in imported_roots(p))]


def lines_of(package: str) -> int:
    return sum(len(p.read_text(encoding="utf-8").splitlines()) for p in (ROOT / package).rglob("*.py"))


def test_the_domain_is_at_most_forty_percent_of_the_code():
    """agent/ is the bottom floor, not the whole house (issue 24: the composition root, the recorder and the
    session's wiring live in app/ and the adapters)."""
    share = lines_of("agent") / sum(lines_of(p) for p in PACKAGES)
    assert share <= 0.40, f"agent/ is {share:.1%} of the code"
