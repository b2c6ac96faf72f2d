"""The figures are written as PNG files."""

from app.plots import plot_summary

from .test_report import hand_made_report


def test_plots_write_the_aggregate_and_one_panel_per_relation(tmp_path):
    paths = plot_summary(hand_made_report()["summary"], tmp_path)
    assert [p.name for p in paths] == ["aggregate.png", "relations.png"]
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
