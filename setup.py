"""Packaging beyond pyproject.toml: the top-level templates/ and data/ ship inside the wheel.

They are mapped to the packages agent.templates and agent.data, so a non-editable install
(`pip install .`) carries them; agent.core.paths finds them with importlib.resources.
"""

from setuptools import find_packages, setup

RESOURCES = {"agent.templates": "templates", "agent.templates.commands": "templates/commands", "agent.data": "data"}

setup(
    packages=find_packages(include=["agent*", "nlu*", "sim*", "voice*"]) + list(RESOURCES),
    package_dir=RESOURCES,
    package_data={
        "agent.core": ["schemas/*.json"],
        "nlu": ["model/**/*", "config.cfg"],
        "sim": ["scenes/*.json", "reach_map.npz"],
        "voice": ["model/*", "whisper-model.txt"],
        "agent.templates": ["*.txt", "*.toml"],
        "agent.templates.commands": ["*.txt"],
        "agent.data": ["*.jsonl"],
    },
)
