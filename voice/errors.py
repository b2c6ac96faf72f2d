"""What can go wrong with voice, as one sentence each (rendered by app/cli.py like every RobotError)."""

from __future__ import annotations

from agent.core.errors import RobotError


class VoiceError(RobotError):
    """Base of the voice adapter's errors."""


class AudioError(VoiceError):
    """A WAV file that cannot be heard: not a WAV, empty, or a sample format we do not read."""


class VoiceModelError(VoiceError):
    """A recogniser or its model is not installed, or the model is not the pinned one."""


class SpeakerError(VoiceError):
    """espeak-ng is missing or failed, or there is no device to play on."""


class NoMicrophone(VoiceError):
    """There is no sound input here."""
