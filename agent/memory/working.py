"""Working memory (paper §3.2), in process: the object-instance segment — scene snapshots by
time, so the scene at command time can be recalled when the cue comes — and the
relational-command segment (the latest command)."""

from __future__ import annotations

from agent.core.outcomes import GroundedCommand
from agent.core.world import Scene


class WorkingMemory:
    """Scene snapshots by time index, and the latest relational command with its scene's time."""

    def __init__(self) -> None:
        self._scenes: list[Scene] = []
        self._command: tuple[GroundedCommand, int] | None = None

    def observe(self, scene: Scene) -> int:
        """Store a snapshot (scenes are immutable); returns its time index."""
        self._scenes.append(scene)
        return len(self._scenes) - 1

    def scene_at(self, t: int) -> Scene:
        if not 0 <= t < len(self._scenes):
            raise KeyError(f"no scene snapshot at time {t} (have 0..{len(self._scenes) - 1})")
        return self._scenes[t]

    @property
    def latest_scene(self) -> Scene | None:
        return self._scenes[-1] if self._scenes else None

    def set_command(self, command: GroundedCommand, t: int) -> None:
        """Remember `command`, given when the scene snapshot `t` was current."""
        self.scene_at(t)
        self._command = (command, t)

    @property
    def latest_command(self) -> tuple[GroundedCommand, int] | None:
        return self._command

    def clear_command(self) -> None:
        self._command = None
