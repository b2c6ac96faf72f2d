"""The progress bar of `spatial-teach evaluate` (tqdm)."""

import io

from app.commands.evaluate import ProgressBar


class Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_on_a_terminal_the_bar_is_redrawn_in_place_and_ends_the_line():
    out = Tty()
    bar = ProgressBar(out)
    for done in range(5):
        bar(done, 4)
    text = out.getvalue()
    assert text.startswith("\r") and text.endswith("\n") and text.count("\n") == 1
    assert "4/4" in text.split("\r")[-1]


def test_into_a_file_it_writes_a_line_per_tenth():
    out = io.StringIO()
    bar = ProgressBar(out)
    for done in range(101):
        bar(done, 100)
    lines = out.getvalue().splitlines()
    assert len(lines) == 11 and "\r" not in out.getvalue()
    assert lines[-1].startswith("evaluating: 100%") and "100/100" in lines[-1]
