"""Figures are written as SVG and PNG, the style applies inside figure functions only."""

import matplotlib

from deniednav.analysis.style import RC, new_figure, save_figure, side_label, styled, zone_text


def test_save_figure_writes_svg_and_png_and_creates_folders(tmp_path):
    fig = new_figure(3, 2)
    fig.add_subplot().plot([0, 1], [1, 0])
    paths = save_figure(fig, tmp_path / "deep" / "er" / "fig.v1")
    assert [p.name for p in paths] == ["fig.v1.svg", "fig.v1.png"]
    assert paths[0].read_text().lstrip().startswith("<?xml")
    assert paths[1].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_same_figure_gives_the_same_svg(tmp_path):
    def draw():
        fig = new_figure(3, 2)
        fig.add_subplot().plot([0, 1, 2], [1, 0, 1])
        return fig

    a, b = save_figure(draw(), tmp_path / "a")[0], save_figure(draw(), tmp_path / "b")[0]
    assert a.read_bytes() == b.read_bytes()


def test_styled_applies_the_rc_settings_and_restores_them():
    before = matplotlib.rcParams["font.size"]

    @styled
    def size() -> float:
        return matplotlib.rcParams["font.size"]

    assert size() == RC["font.size"]
    assert matplotlib.rcParams["font.size"] == before


def test_side_labels():
    assert [side_label(s) for s in (0, 3.0, 2.5)] == ["clean", "3x3", "2.5x2.5"]
    assert [zone_text(s) for s in (0.0, 3)] == ["clean", "3x3 m"]
