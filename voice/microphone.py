"""Frames from a sound device (`--listen mic[:DEVICE]`), with one clear sentence when there is none.

The `sounddevice` package (in the `speech` extra) over PortAudio (Debian `libportaudio2`).
Debian's PortAudio has no PulseAudio host API of its own: it reaches a desktop's sound server
(PulseAudio, or PipeWire's pulse server) through ALSA's pulse plugin (`libasound2-plugins`,
which makes ALSA's "default" device the server's default source), and a sound card directly.

- The device: `mic` is PortAudio's default input device, or else the first device that has
  inputs; `mic:NAME` picks one by its PortAudio name (exactly, else a unique part of it) or index.
- The format: 16 kHz mono 16-bit when the device takes it; otherwise its own rate and channel
  count, mixed down and resampled here (`StreamResampler`: block by block, the same samples as
  resampling the whole recording at once).
- Capture runs in PortAudio's own thread into a queue, so nothing is lost while an utterance is
  being recognised; `close()` (from any thread) stops the stream and ends `frames()`. A device
  that stops delivering (its sound server went away) ends `frames()` with `NoMicrophone`.
"""

from __future__ import annotations

import logging
import queue
import threading
from math import gcd
from typing import Any, Iterator

import numpy as np

from voice.audio import SAMPLE_RATE, to_int16
from voice.errors import NoMicrophone

logger = logging.getLogger(__name__)

INSTEAD = "use --listen FILE.wav instead"
POLL = 0.1
"""Seconds `frames()` waits for a block before it looks whether it was closed or the device stopped."""


def sounddevice_module() -> Any:
    """`sounddevice`, or NoMicrophone saying which part is missing."""
    try:
        import sounddevice
    except ImportError:
        raise NoMicrophone(f'the microphone needs the sounddevice package (pip install -e ".[speech]"); {INSTEAD}') from None
    except OSError:  # the package is there, PortAudio is not
        raise NoMicrophone(f"the microphone needs PortAudio (apt-get install libportaudio2); {INSTEAD}") from None
    return sounddevice


def input_devices(sd: Any) -> list[dict[str, Any]]:
    """PortAudio's devices that have inputs, each with its `index`."""
    try:
        devices = sd.query_devices()
    except Exception:  # PortAudio could not even list them
        return []
    return [dict(d) for d in devices if d["max_input_channels"] > 0]


def choose_device(sd: Any, name: str | None = None) -> dict[str, Any]:
    """The input device `name` means (None: the default one, else the first with inputs)."""
    devices = input_devices(sd)
    if not devices:
        raise NoMicrophone(f"there is no sound input device on this machine; {INSTEAD}")
    if name is None:
        try:
            default = dict(sd.query_devices(kind="input"))
        except Exception:  # no default input device: PortAudio says -1
            return devices[0]
        return next((d for d in devices if d["index"] == default["index"]), devices[0])
    if name.strip().isdigit():
        found = [d for d in devices if d["index"] == int(name)]
    else:
        wanted = name.strip().lower()
        found = [d for d in devices if d["name"].lower() == wanted] or \
                [d for d in devices if wanted in d["name"].lower()]
    if len(found) != 1:
        listed = ", ".join(f"{d['index']} '{d['name']}'" for d in devices)
        how = "matches" if not found else "is unique among"
        raise NoMicrophone(f"no sound input device {how} '{name}' (the input devices here: {listed}); "
                           f"use --listen mic:NAME with one of them, or --listen FILE.wav")
    return found[0]


class StreamResampler:
    """Polyphase resampling of a stream from `rate` to `target` Hz, one block at a time.

    Equal (to float rounding) to `scipy.signal.resample_poly` of the whole stream at once:
    each step resamples the new input with `margin` samples of context on either side, where
    `margin` covers the filter's half length and is a multiple of the decimation, so the
    output samples line up. The price is `margin` input samples of delay (10 ms at 44.1 kHz).
    """

    def __init__(self, rate: int, target: int = SAMPLE_RATE) -> None:
        g = gcd(int(rate), int(target))
        self.up, self.down = int(target) // g, int(rate) // g
        half = -(-10 * max(self.up, self.down) // self.up) + 1  # resample_poly's filter half length, in input samples
        self.margin = self.down * -(-half // self.down)
        self._buffer = np.zeros(self.margin)  # left context: resample_poly pads the start with zeros
        self._taken = 0  # input samples turned into output so far
        self._given = 0  # output samples so far

    def __call__(self, block: np.ndarray) -> np.ndarray:
        if self.up == self.down:
            return np.asarray(block, np.float64)
        self._buffer = np.concatenate([self._buffer, np.asarray(block, np.float64)])
        n = (len(self._buffer) - 2 * self.margin) // self.down * self.down
        if n <= 0:
            return np.zeros(0)
        return self._step(n, 2 * self.margin + n)

    def flush(self) -> np.ndarray:
        """The rest, as if the stream ended here (zeros after it, as resample_poly assumes)."""
        if self.up == self.down:
            return np.zeros(0)
        rest = len(self._buffer) - self.margin
        total = -(-(self._taken + rest) * self.up // self.down)  # resample_poly's output length
        n = self.down * -(-rest // self.down)
        self._buffer = np.concatenate([self._buffer, np.zeros(n + 2 * self.margin - len(self._buffer))])
        wanted = total - self._given
        return self._step(n, len(self._buffer))[:max(wanted, 0)]

    def _step(self, n: int, end: int) -> np.ndarray:
        from scipy.signal import resample_poly

        y = resample_poly(self._buffer[:end], self.up, self.down)
        first = self.margin * self.up // self.down
        out = y[first:first + n * self.up // self.down]
        self._buffer = self._buffer[n:]
        self._taken += n
        self._given += len(out)
        return out


class Microphone:
    """A sound input device as a stream of 16 kHz mono int16 frames: `open()`, `frames()`, `close()`."""

    def __init__(self, device: str | None = None, *, block_seconds: float = 0.03) -> None:
        self.device_name = device
        self.block_seconds = block_seconds
        self.device: dict[str, Any] | None = None
        self.rate = SAMPLE_RATE
        self.channels = 1
        self._stream: Any = None
        self._blocks: queue.Queue[np.ndarray] = queue.Queue()
        self._closed = threading.Event()
        self._stopped = threading.Event()  # the stream finished by itself or was closed
        self._lock = threading.Lock()

    @property
    def description(self) -> str:
        d = self.device or {}
        done = ([f"{self.channels} channels mixed down"] if self.channels > 1 else []) + \
            ([f"resampled to {SAMPLE_RATE} Hz"] if self.rate != SAMPLE_RATE else [])
        return f"'{d.get('name', '?')}' ({', '.join([f'{self.rate} Hz', *done])})"

    def open(self) -> Microphone:
        """Choose the device and start capturing; NoMicrophone in one sentence if that cannot be done."""
        sd = sounddevice_module()
        self.device = choose_device(sd, self.device_name)
        index = self.device["index"]
        self.rate, self.channels = self._format(sd, index)
        try:
            self._stream = sd.InputStream(device=index, samplerate=self.rate, channels=self.channels, dtype="int16",
                                          blocksize=max(1, round(self.block_seconds * self.rate)),
                                          callback=self._on_block, finished_callback=self._stopped.set)
            self._stream.start()
        except Exception as e:  # sounddevice.PortAudioError: busy, gone, refused
            self.close()
            raise NoMicrophone(f"the sound input device '{self.device['name']}' could not be opened "
                               f"({_reason(e)}); {INSTEAD}") from None
        logger.info("listening to %s", self.description)
        return self

    def _format(self, sd: Any, index: int) -> tuple[int, int]:
        """16 kHz mono if the device takes it; else its own rate, and mono or two channels."""
        assert self.device is not None
        rates = [SAMPLE_RATE, int(self.device["default_samplerate"])]
        channels = [1, min(2, int(self.device["max_input_channels"]))]
        last: Exception | None = None
        for rate in rates:
            for ch in channels:
                try:
                    sd.check_input_settings(device=index, channels=ch, dtype="int16", samplerate=rate)
                    return rate, ch
                except Exception as e:
                    last = e
        raise NoMicrophone(f"the sound input device '{self.device['name']}' takes neither {SAMPLE_RATE} Hz nor its own "
                           f"{rates[1]} Hz as 16-bit audio ({_reason(last)}); {INSTEAD}")

    def _on_block(self, indata: np.ndarray, frames: int, time: Any, status: Any) -> None:
        """PortAudio's thread: keep the block; never block, never raise."""
        if status:
            logger.debug("sound input: %s", status)
        self._blocks.put(indata.copy())

    def frames(self) -> Iterator[np.ndarray]:
        """16 kHz mono int16 frames as they are captured, until `close()`.

        NoMicrophone if the device stops delivering by itself (e.g. its sound server ended).
        """
        if self._closed.is_set():
            return
        if self._stream is None:
            self.open()
        resample = StreamResampler(self.rate)
        while True:
            try:
                block = self._blocks.get(timeout=POLL)
            except queue.Empty:
                if self._closed.is_set():
                    return
                if self._stopped.is_set():
                    raise NoMicrophone(f"the sound input device {self.description} stopped delivering audio; {INSTEAD}") from None
                continue
            if (self.rate, self.channels) == (SAMPLE_RATE, 1):
                out = block[:, 0]
            else:
                out = to_int16(resample(block.astype(np.float64).mean(axis=1)))
            if out.size:
                yield out

    def close(self) -> None:
        """Stop capturing (idempotent, from any thread); `frames()` ends once it has yielded what was captured."""
        with self._lock:
            self._closed.set()
            stream, self._stream = self._stream, None
        if stream is not None:
            try:  # abort, not stop: stop waits for a block, which a silent server may never send
                stream.abort()
                stream.close()
            except Exception as e:  # a server that is gone already
                logger.debug("closing the sound input: %s", e)

    def __enter__(self) -> Microphone:
        return self.open() if self._stream is None else self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _reason(e: BaseException | None) -> str:
    text = str(e or "unknown error").strip().splitlines()
    return text[0] if text else type(e).__name__


def microphone_frames(device: str | None = None) -> Iterator[np.ndarray]:
    """16 kHz mono int16 frames from a sound input device, until the generator is closed."""
    with Microphone(device).open() as mic:
        yield from mic.frames()
