"""Packaging beyond pyproject.toml: the top-level templates/ and data/ ship inside the wheel, and
the feasibility check's compiled inner loop (sim/_native.c) is built.

They are mapped to the packages agent.templates and agent.data, so a non-editable install
(`pip install .`) carries them; agent.core.paths finds them with importlib.resources.
"""

from setuptools import Extension, find_packages, setup

RESOURCES = {"agent.templates": "templates", "agent.templates.commands": "templates/commands", "agent.data": "data"}

setup(
    packages=find_packages(include=["agent*", "app*", "nlu*", "recorder*", "sim*", "voice*"]) + list(RESOURCES),
    package_dir=RESOURCES,
    # No -ffast-math, no fused multiply-add: the kernel must compute the doubles numpy computes.
    ext_modules=[Extension("sim._native", ["sim/_native.c"], extra_compile_args=["-O2", "-ffp-contract=off"])],
    package_data={
        "agent.core": ["schemas/*.json"],
        "nlu": ["model/**/*", "config.cfg", "kind.cfg"],
        "sim": ["scenes/*.json", "reach_map.npz"],
        "voice": ["model/*", "whisper-model.txt"],
        "agent.templates": ["*.txt", "*.toml"],
        "agent.templates.commands": ["*.txt"],
        "agent.data": ["*.jsonl"],
    },
)
