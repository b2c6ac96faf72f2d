"""Whether two trained models are the same bits, and what besides their inputs decides those bits.

Training is deterministic for one seed, templates and config on one machine (PYTHONHASHSEED does
not matter: tests/nlu/test_build.py; nor do thread counts: docs/nlu.md). Across machines it is
not: blis, thinc's matrix library, picks its kernels for the CPU at run time ('generic' on a CPU
it does not know, 'haswell', 'zen', 'skx', ...), each rounding differently; over 1600 steps the weights
drift apart (same start; per layer correlated 0.5-0.99 at the end). So the training record keeps the
environment, and a rebuilt model is compared with the shipped one only where they agree.
"""

from __future__ import annotations

import ctypes
import hashlib
import importlib
import platform
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

LIBRARIES = ("spacy", "thinc", "numpy", "blis")


def blis_kernel() -> str:
    """The sub-configuration (kernel set) blis chose for this CPU, e.g. 'generic' or 'haswell'."""
    try:
        import blis.py

        lib = ctypes.CDLL(blis.py.__file__)
        lib.bli_arch_query_id.restype = ctypes.c_int
        lib.bli_arch_string.argtypes = [ctypes.c_int]
        lib.bli_arch_string.restype = ctypes.c_char_p
        name: bytes = lib.bli_arch_string(lib.bli_arch_query_id())
        return name.decode()
    except (ImportError, OSError, AttributeError):
        return "unknown"


SIMD_LEVELS = ("AVX512_SKX", "AVX512F", "AVX2", "AVX", "SSE42")
"""numpy's dispatch targets, widest first: the first one this CPU has names its level."""


def simd_level() -> str:
    """The widest SIMD level numpy dispatches to on this CPU, e.g. 'AVX512_SKX' or 'AVX2'.

    numpy picks its loops by CPU at run time, and wider loops round sums differently, so the same
    inputs, versions and blis kernel can train other bits on another CPU (seen 2026-12-24: the model
    shipped then, rebuilt on an AVX-512 machine, differed in every weight file).
    """
    try:
        features: dict[str, bool] = importlib.import_module("numpy._core._multiarray_umath").__cpu_features__
    except (ImportError, AttributeError):
        return "unknown"
    return next((level for level in SIMD_LEVELS if features.get(level)), "baseline")


def _version(name: str) -> str:
    try:
        return version(name)
    except PackageNotFoundError:
        return "absent"


def training_environment() -> dict[str, str]:
    """What decides a model's bits besides the inputs training.json hashes."""
    return {
        "python": ".".join(platform.python_version_tuple()[:2]),
        "machine": platform.machine(),
        **{name: _version(name) for name in LIBRARIES},
        "blis_kernel": blis_kernel(),
        "numpy_simd": simd_level(),
    }


INPUTS = ("templates_sha256", "config_sha256", "kind_config_sha256", "synthesis_version", "seed", "n_train", "n_dev", "max_steps")
"""The training record's fields that name what a model was trained from."""


def _changes(old: dict[str, Any], new: dict[str, Any], keys: list[str]) -> list[str]:
    return [f"{k} {old.get(k, '?')} -> {new.get(k, '?')}" for k in keys if old.get(k) != new.get(k)]


def input_differences(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    """'field old -> new' for every training input in which two training records differ."""
    return _changes(old, new, list(INPUTS))


def environment_differences(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    """'key old -> new' for every difference in the recorded environments (or that one has none)."""
    a, b = old.get("environment"), new.get("environment")
    if a is None or b is None:
        return ["no environment recorded (trained before training.json kept one)"]
    return _changes(a, b, sorted(set(a) | set(b)))


def model_files(model_dir: Path) -> dict[str, str]:
    """sha256 of every file under the model directory, by relative path."""
    root = Path(model_dir)
    return {
        p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def differing_files(a: Path, b: Path) -> list[str]:
    """Relative paths present in only one of the two model directories or different in content."""
    fa, fb = model_files(a), model_files(b)
    return sorted(k for k in set(fa) | set(fb) if fa.get(k) != fb.get(k))
