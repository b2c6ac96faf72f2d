"""An ending signal that a library swallowed on its way up (transitions catches BaseException in its
finalize callbacks and only logs it) still ends the run, with no stray log line."""

from __future__ import annotations

import logging
import signal

import pytest

from app import cli


def _finalize_record(kind: str) -> logging.LogRecord:
    return logging.LogRecord("transitions.core", logging.ERROR, "core.py", 432,
                             "%sWhile executing finalize callbacks a %s occurred: %s.", ("", kind, ""), None)


def test_transitions_line_for_a_signal_in_its_finalize_callbacks_is_dropped() -> None:
    assert not cli.not_an_ending_signal(_finalize_record("Terminated"))
    assert not cli.not_an_ending_signal(_finalize_record("KeyboardInterrupt"))


def test_transitions_line_for_a_real_error_in_its_finalize_callbacks_is_kept() -> None:
    assert cli.not_an_ending_signal(_finalize_record("ValueError"))


def test_a_swallowed_signal_is_raised_at_the_next_check(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(cli, "_received", [])
    cli.raise_if_signalled()  # nothing received: nothing raised
    monkeypatch.setattr(cli, "_received", [int(signal.SIGTERM)])
    with pytest.raises(cli.Terminated) as raised:
        cli.raise_if_signalled()
    assert raised.value.signum == signal.SIGTERM
