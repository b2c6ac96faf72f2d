"""Reading any WAV file a person may hand the robot, bounded before anything is allocated.

The stdlib `wave` module reads only integer PCM and refuses float32 and WAVE_FORMAT_EXTENSIBLE
files (what many recorders write), and it believes the header: a rate of 0 or 4294967295, or a
data chunk that claims gigabytes, becomes a traceback or an allocation the machine cannot make.
Here the RIFF chunks are parsed directly and every number is checked against a sane bound first.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np

from voice.errors import AudioError

PCM, FLOAT, EXTENSIBLE = 1, 3, 0xFFFE
"""The format tags read: integer PCM, IEEE float, and the extensible header around either."""
MIN_RATE, MAX_RATE = 1_000, 384_000
"""Sample rates (Hz) accepted: below 1 kHz no speech is left; above 384 kHz no sound card records."""
MAX_CHANNELS = 32
MAX_SECONDS = 600.0
"""The longest recording read: ten minutes (a long chat's worth of speech; more is a mistake)."""
MAX_BYTES = 256_000_000
"""No larger file is read into memory (ten minutes of 48 kHz stereo float32 is 230 MB)."""
INTEGER_WIDTHS, FLOAT_WIDTHS = (8, 16, 24, 32), (32, 64)


@dataclass(frozen=True)
class WavFormat:
    tag: int
    """PCM or FLOAT (an extensible header is read as the format it wraps)."""
    channels: int
    rate: int
    bits: int


def read_pcm(path: str | Path | BinaryIO) -> tuple[np.ndarray, int]:
    """The file's samples mixed down to mono, as float64 on the int16 scale, and its rate (Hz)."""
    data = _read_bytes(path)
    name = getattr(path, "name", None) or str(path)
    if not data:
        raise AudioError(f"{name} is empty (0 bytes), not a WAV file")
    fmt, samples = _chunks(data, name)
    frame = fmt.channels * fmt.bits // 8
    n = len(samples) // frame
    if n == 0:
        raise AudioError(f"{name} holds no audio")
    if n / fmt.rate > MAX_SECONDS:
        raise AudioError(f"{name} is {n / fmt.rate:.0f} s long; at most {MAX_SECONDS:.0f} s are read")
    x = _decode(samples[:n * frame], fmt)
    return (x.reshape(n, fmt.channels).mean(axis=1) if fmt.channels > 1 else x), fmt.rate


def _read_bytes(path: str | Path | BinaryIO) -> bytes:
    if hasattr(path, "read"):
        data = path.read(MAX_BYTES + 1)
    else:
        p = Path(path)
        try:
            if p.stat().st_size > MAX_BYTES:
                raise AudioError(f"{p} is {p.stat().st_size / 1e6:.0f} MB; at most {MAX_BYTES / 1e6:.0f} MB are read")
            data = p.read_bytes()
        except OSError as e:
            raise AudioError(f"{p}: cannot read it ({e.strerror or e})") from None
    if len(data) > MAX_BYTES:
        raise AudioError(f"the recording is larger than {MAX_BYTES / 1e6:.0f} MB; it is not read")
    return bytes(data)


def _chunks(data: bytes, name: str) -> tuple[WavFormat, bytes]:
    """The format and the data chunk's bytes (a data chunk claiming more than the file holds is cut to the file)."""
    if len(data) < 12 or data[:4] not in (b"RIFF", b"RIFX") or data[8:12] != b"WAVE":
        raise AudioError(f"{name} is not a WAV file (no RIFF/WAVE header)")
    if data[:4] == b"RIFX":
        raise AudioError(f"{name} is a big-endian (RIFX) WAV file, which is not read; convert it to little-endian")
    fmt: WavFormat | None = None
    at = 12
    while at + 8 <= len(data):
        kind, size = data[at:at + 4], struct.unpack_from("<I", data, at + 4)[0]
        body = data[at + 8:at + 8 + size]
        if kind == b"fmt ":
            fmt = _format(body, name)
        elif kind == b"data":
            if fmt is None:
                raise AudioError(f"{name}: its data chunk comes before its format (fmt) chunk")
            return fmt, body
        at += 8 + size + (size & 1)
    raise AudioError(f"{name} holds no {'format (fmt)' if fmt is None else 'data'} chunk")


def _format(body: bytes, name: str) -> WavFormat:
    if len(body) < 16:
        raise AudioError(f"{name}: its format (fmt) chunk is {len(body)} bytes, too short")
    tag, channels, rate, _, _, bits = struct.unpack_from("<HHIIHH", body)
    if tag == EXTENSIBLE:
        if len(body) < 26:
            raise AudioError(f"{name}: its extensible format chunk is {len(body)} bytes, too short")
        tag = struct.unpack_from("<H", body, 24)[0]  # the sub-format GUID begins with the wrapped tag
    if tag not in (PCM, FLOAT):
        raise AudioError(f"{name}: format {tag} is not read (integer PCM or IEEE float are)")
    if not 1 <= channels <= MAX_CHANNELS:
        raise AudioError(f"{name}: {channels} channels; 1 to {MAX_CHANNELS} are read")
    if not MIN_RATE <= rate <= MAX_RATE:
        raise AudioError(f"{name}: a sample rate of {rate} Hz; {MIN_RATE} to {MAX_RATE} Hz are read")
    if bits not in (INTEGER_WIDTHS if tag == PCM else FLOAT_WIDTHS):
        kind = "integer" if tag == PCM else "float"
        raise AudioError(f"{name}: {bits}-bit {kind} samples are not read (use 16-bit PCM)")
    return WavFormat(tag, channels, rate, bits)


def _decode(raw: bytes, fmt: WavFormat) -> np.ndarray:
    """Samples as float64 on the int16 scale (full scale = 32768)."""
    if fmt.tag == FLOAT:
        x = np.frombuffer(raw, dtype="<f4" if fmt.bits == 32 else "<f8").astype(np.float64)
        return np.nan_to_num(x, nan=0.0, posinf=1.0, neginf=-1.0).clip(-1.0, 1.0) * 32768.0
    if fmt.bits == 8:
        return (np.frombuffer(raw, dtype=np.uint8).astype(np.float64) - 128.0) * 256.0
    if fmt.bits == 24:
        b = np.frombuffer(raw, dtype=np.uint8).reshape(-1, 3).astype(np.int32)
        v = b[:, 0] | (b[:, 1] << 8) | (b[:, 2] << 16)
        return np.where(v >= 1 << 23, v - (1 << 24), v).astype(np.float64) / 256.0
    dtype = "<i2" if fmt.bits == 16 else "<i4"
    x = np.frombuffer(raw, dtype=dtype).astype(np.float64)
    return x if fmt.bits == 16 else x / 65536.0
