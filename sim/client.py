"""The only place that connects to and disconnects from pybullet physics servers.

Every world gets its own `BulletClient`, so several worlds live side by side in one
process (tests, parallel evaluation) without sharing pybullet's global state.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import logging
import contextlib
import io
import os
import sys
import threading
import time
from typing import IO, Iterator, TypeAlias

logger = logging.getLogger(__name__)


_LIBC = ctypes.CDLL(None)


@contextlib.contextmanager
def _quiet_fd(stream: IO[str]) -> Iterator[None]:
    """Silence C-level prints to a standard stream's file descriptor.

    pybullet prints "pybullet build time" (stderr) on import and "argv[0]=" (stdout) on
    connect; on stdout that would corrupt transcripts and JSON Lines the CLI writes.
    """
    try:
        fd = stream.fileno()
    except (AttributeError, OSError, ValueError):  # captured or replaced stream: nothing to guard
        yield
        return
    stream.flush()
    saved = os.dup(fd)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
        yield
    finally:
        _LIBC.fflush(None)  # C stdio buffers what it prints to a pipe: empty it while it still goes nowhere
        os.dup2(saved, fd)
        os.close(saved)
        os.close(devnull)


_diverted = False


def _divert_c_stdout() -> None:
    """For good: the C level's stdout goes to /dev/null, Python's sys.stdout to the real one.

    pybullet's window thread prints ("ven = Mesa/X.org", "numActiveThreads = 0", ...) whenever
    it likes, not only while connecting, so silencing fd 1 for a moment is not enough. Python
    code keeps printing to the terminal or pipe through a duplicate of the original descriptor.
    """
    global _diverted
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # captured or replaced stream: nothing to guard
        return
    if _diverted:
        return
    sys.stdout.flush()
    real = os.dup(fd)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)
    sys.stdout = io.TextIOWrapper(io.FileIO(real, "w"), encoding=sys.stdout.encoding, errors=sys.stdout.errors,
                                  line_buffering=True)
    _diverted = True


with _quiet_fd(sys.stderr):
    import pybullet as p
    import pybullet_data
    from pybullet_utils import bullet_client as bc

BulletClient: TypeAlias = bc.BulletClient
"""A physics client. pybullet ships no type information, so for mypy this is Any: the client's
methods are checked by the tests, not by the type checker."""


def display_available() -> bool:
    """True when an X display can really be opened.

    Why a probe: `p.connect(p.GUI)` without an X server does not raise, it ends the whole
    process with exit code 1 (library-notes §4). So we ask Xlib ourselves first.
    """
    lib = ctypes.util.find_library("X11")
    if not os.environ.get("DISPLAY") or lib is None:
        return False
    try:
        x11 = ctypes.cdll.LoadLibrary(lib)
    except OSError:
        return False
    x11.XOpenDisplay.restype = ctypes.c_void_p
    handle = x11.XOpenDisplay(None)
    if handle:
        x11.XCloseDisplay(ctypes.c_void_p(handle))
    return bool(handle)


DISPLAY_LOST = threading.Event()
"""Set once the X display of a pybullet window went away (the X server ended, or its connection broke)."""
DISPLAY_LOST_MESSAGE = b"spatial-teach: the window's display went away; going on without the window\n"

_X_IO_HANDLER = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p)
_x_io_handler: object = None
"""Kept referenced: Xlib holds only the C pointer of the callback."""


_gui_clients: set[int] = set()
"""The physics client ids connected with a window (asked without a pybullet call, which may wait on the window)."""


def _on_display_lost(display: object) -> int:
    """Xlib's fatal I/O error handler, in pybullet's window thread.

    Returning would let Xlib end the whole process (exit code 1, no `finally`, the recording
    without its footer, the lines typed after never answered). So the window thread says so once
    and then waits for good; physics and every other pybullet call go on without the window
    (checked under Xvfb: stepping and poses still work), and the session carries on headless.
    """
    if not DISPLAY_LOST.is_set():
        DISPLAY_LOST.set()
        try:
            os.write(2, DISPLAY_LOST_MESSAGE)
        except OSError:  # no terminal left either
            pass
    while True:
        time.sleep(3600)


def _survive_display_loss() -> None:
    """Install `_on_display_lost` as Xlib's I/O error handler (once, before the window opens)."""
    global _x_io_handler
    lib = ctypes.util.find_library("X11")
    if _x_io_handler is not None or lib is None:
        return
    x11 = ctypes.cdll.LoadLibrary(lib)
    x11.XSetIOErrorHandler.argtypes = [_X_IO_HANDLER]
    _x_io_handler = _X_IO_HANDLER(_on_display_lost)
    x11.XSetIOErrorHandler(_x_io_handler)


def connect(gui: bool = False) -> tuple[BulletClient, str | None]:
    """A new physics client (DIRECT, or GUI when asked and possible) and why GUI was refused, if it was."""
    refused = None
    mode = p.DIRECT
    if gui:
        if display_available():
            mode = p.GUI
        else:
            refused = "no display available (DISPLAY unset or X server unreachable); running without a window"
            logger.debug("--gui: %s", refused)  # the caller tells the person, once (world.gui_message)
    # The GUI's OpenGL set-up prints Mesa and thread messages ("ven = Mesa/X.org", ...) on the C
    # level's stdout; they would land in the chat.
    if mode == p.GUI:
        _divert_c_stdout()
        _survive_display_loss()
    with _quiet_fd(sys.stdout):
        client = bc.BulletClient(connection_mode=mode)
    if mode == p.GUI:
        _gui_clients.add(client._client)
    client.setAdditionalSearchPath(pybullet_data.getDataPath())
    return client, refused


def disconnect(client: BulletClient | None) -> None:
    if client is None:
        return
    if DISPLAY_LOST.is_set() and client._client in _gui_clients:
        # Its window thread waits for good (`_on_display_lost`): disconnecting would wait for it too,
        # and so would BulletClient.__del__ at exit, unless the client is marked as gone.
        client._client = -1
        return
    try:
        with _quiet_fd(sys.stdout), _quiet_fd(sys.stderr):  # the GUI says goodbye on stdout too
            client.disconnect()
    except p.error:  # already disconnected
        pass
