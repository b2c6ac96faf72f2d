"""`chat --speak` with a real sound device: a PulseAudio daemon of the test's own (sound_server.py).

The chat runs as a person runs it, a subprocess playing each reply with aplay through ALSA's
pulse plugin into the daemon's default sink, whose loudspeaker thread records what is played.
The replies are compared with what espeak-ng synthesises for the same text in the test. Without
the Debian packages (espeak-ng, pulseaudio, libasound2-plugins, alsa-utils for aplay) these
tests skip with the package's name; .ci/run installs them.
"""

from __future__ import annotations

import glob
import os
import re
import shutil
import time
from pathlib import Path
from typing import Iterator

import numpy as np
import pytest
from scipy.signal import correlate

from tests.voice.sound_server import SoundServer, client_env, missing_player
from tests.voice.test_microphone import ListeningChat
from voice.audio import SAMPLE_RATE
from voice.espeak import EspeakSpeaker

COMMAND = "put the cup to the right of the plate"
REPLY = "I am sorry, I don't know what 'to the right of' means yet, can you show me what to do?"
HELLO = ["Hello! Tell me where to put something, for example: put the cup to the right of the plate.",
         "I am still waiting for you to show me where the cup goes to the right of the plate."]
"""The two replies of one turn that `hello` gets after COMMAND."""
NO_DEVICE = ("spatial-teach: there is no sound device to play on, so the robot's replies are only printed "
             "from now on (--speak-to DIR writes them as WAV files instead)")


@pytest.fixture
def sound_server(espeak: None, tmp_path: Path) -> Iterator[SoundServer]:
    reason = missing_player()
    if reason:
        pytest.skip(reason)
    with SoundServer(tmp_path / "pulse") as server:
        yield server


def speaking_chat(env: dict[str, str], tmp_path: Path, *lines: str) -> tuple[ListeningChat, int, float]:
    """`chat --speak` with `lines` typed (piped), then /quit: the chat, its exit code, and its seconds after /quit."""
    chat = ListeningChat(["--speak"], env, tmp_path)
    for line in (*lines, "/quit"):
        chat.type(line)
    code, seconds = chat.end(timeout=300)
    return chat, code, seconds


def heard_until_quiet(server: SoundServer, quiet: float = 0.5, timeout: float = 10.0) -> np.ndarray:
    """What the loudspeaker has played, once `quiet` seconds of silence follow the last sound."""
    deadline = time.monotonic() + timeout
    while True:
        played = server.played()
        sound = np.flatnonzero(played)
        if (sound.size and len(played) - sound[-1] > quiet * SAMPLE_RATE) or time.monotonic() > deadline:
            return played
        time.sleep(0.1)


def trimmed(pcm: np.ndarray) -> np.ndarray:
    """From the first non-zero sample to the last: a reply without espeak-ng's own silence around it."""
    sound = np.flatnonzero(pcm)
    return pcm[sound[0]:sound[-1] + 1] if sound.size else pcm[:0]


def where(played: np.ndarray, reply: np.ndarray) -> int:
    """Where `reply` best matches in `played` (cross-correlation); the caller checks it is there."""
    return int(np.argmax(correlate(played.astype(np.float64), reply.astype(np.float64), mode="valid", method="fft")))


@pytest.mark.slow
def test_chat_speak_plays_the_reply_to_a_typed_command_into_the_sound_server(
        sound_server: SoundServer, tmp_path: Path) -> None:
    chat, code, seconds = speaking_chat(sound_server.env, tmp_path, COMMAND)
    assert (code, chat.out, chat.err) == (0, [f"robot: {REPLY}"], [])
    played = trimmed(heard_until_quiet(sound_server))
    said = trimmed(EspeakSpeaker().synthesise(REPLY))
    rms = float(np.sqrt(np.mean(played.astype(np.float64) ** 2)))
    assert rms > 500, f"the loudspeaker played silence (rms {rms:.0f})"
    # as long as the reply espeak-ng says for the text (about 5 s), and the same samples: nothing lost or resampled
    assert abs(len(played) - len(said)) / SAMPLE_RATE < 0.02, (len(played) / SAMPLE_RATE, len(said) / SAMPLE_RATE)
    assert np.array_equal(played, said)


@pytest.mark.slow
def test_chat_speak_plays_the_replies_whole_one_after_the_other_in_the_order_they_are_printed(
        sound_server: SoundServer, tmp_path: Path) -> None:
    chat, code, _ = speaking_chat(sound_server.env, tmp_path, COMMAND, "hello")  # two turns, the second of two replies
    replies = [REPLY, *HELLO]
    assert (code, chat.out, chat.err) == (0, [f"robot: {r}" for r in replies], [])
    played = heard_until_quiet(sound_server)
    ends = 0
    rest = played.copy()
    for text in replies:
        said = trimmed(EspeakSpeaker().synthesise(text))
        at = where(played, said)
        assert np.array_equal(played[at:at + len(said)], said), f"{text!r} was not played whole"
        assert at >= ends, f"{text!r} began {(ends - at) / SAMPLE_RATE:.2f} s before the reply before it ended"
        ends = at + len(said)
        rest[at:at + len(said)] = 0
    assert not rest.any(), "the loudspeaker played something besides the replies"


def test_with_no_sound_server_chat_speak_says_so_once_and_goes_on_with_printed_replies(
        espeak: None, tmp_path: Path) -> None:
    reason = missing_player()
    if reason:
        pytest.skip(reason)
    if glob.glob("/dev/snd/pcmC*D*p"):
        pytest.skip(f"this machine has sound output devices of its own ({', '.join(glob.glob('/dev/snd/pcmC*D*p'))})")
    env = client_env(f"unix:{tmp_path / 'no-server-here'}", tmp_path)  # all installed, no daemon running
    chat, code, _ = speaking_chat(env, tmp_path, COMMAND, "hello")
    assert (code, chat.out) == (0, [f"robot: {r}" for r in (REPLY, *HELLO)])
    assert chat.err == [NO_DEVICE]


@pytest.mark.slow
def test_a_sound_server_that_goes_away_is_said_once_and_the_chat_goes_on(
        sound_server: SoundServer, tmp_path: Path) -> None:
    chat = ListeningChat(["--speak"], sound_server.env, tmp_path)
    chat.type(COMMAND)
    chat.wait_for(f"^robot: {re.escape(REPLY)}$", timeout=300)
    sound_server.kill()  # while the first reply plays, or just after
    chat.type("hello")
    chat.type("/quit")
    code, seconds = chat.end(timeout=60)
    assert (code, chat.out) == (0, [f"robot: {r}" for r in (REPLY, *HELLO)])
    assert chat.err == [NO_DEVICE] and seconds < 20  # aplay ends at once when its server goes away (no 30 s wait)


def test_chat_speak_without_aplay_says_what_to_install_before_the_chat_starts(espeak: None, tmp_path: Path) -> None:
    bin_dir = tmp_path / "bin"  # a PATH with espeak-ng and nothing else
    bin_dir.mkdir()
    espeak_ng = shutil.which("espeak-ng")
    assert espeak_ng is not None
    os.symlink(espeak_ng, bin_dir / "espeak-ng")
    chat, code, _ = speaking_chat({"PATH": str(bin_dir)}, tmp_path, COMMAND)
    assert (code, chat.out) == (1, [])
    assert chat.err == ["spatial-teach: there is no audio player (aplay) here (apt-get install alsa-utils); "
                        "use --speak-to DIR to write the replies instead"]
