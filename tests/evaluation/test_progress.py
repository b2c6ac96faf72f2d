"""The progress bar of `spatial-teach evaluate`."""

import io

from agent.commands.evaluate import ProgressBar


class Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_on_a_terminal_the_bar_is_redrawn_in_place_and_ends_the_line():
    out = Tty()
    bar = ProgressBar(out, width=10)
    for done in range(5):
        bar(done, 4)
    text = out.getvalue()
    assert text.count("\r") == 5 and text.endswith("\n")
    assert "[##########] 4/4 runs" in text


def test_into_a_file_it_writes_a_line_per_tenth():
    out = io.StringIO()
    bar = ProgressBar(out, width=10)
    for done in range(101):
        bar(done, 100)
    lines = out.getvalue().splitlines()
    assert len(lines) == 11 and lines[-1].startswith("evaluating [##########] 100/100")
