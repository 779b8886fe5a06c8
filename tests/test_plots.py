"""reflexlib.viz.plots: the bars and marks that put our values beside the paper's."""
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from reflexlib.viz import plots  # noqa: E402


def _markers(ax, marker: str) -> list[tuple[float, float]]:
    """Every (x, y) drawn with ``marker`` on ``ax``."""
    return [(float(x), float(y)) for ln in ax.get_lines() if ln.get_marker() == marker
            for x, y in zip(ln.get_xdata(), ln.get_ydata())]


def test_crossed_dots_are_the_ones_named_and_on_their_dots():
    fig, ax = plt.subplots()
    points = [np.array([1.0, np.nan, 3.0]), np.array([2.0, 4.0])]
    crossed = [np.array([False, True, True]), np.array([False, False])]
    plots.bars(ax, ["a", "b"], [2.0, 3.0], [1.0, 1.0], points, crossed=crossed)
    dots, crosses = _markers(ax, "o"), _markers(ax, "x")
    assert len(dots) == 4
    # the NaN value draws nothing, crossed or not; the crossed 3.0 sits on its dot
    assert len(crosses) == 1 and crosses[0] in dots and crosses[0][1] == 3.0
    plt.close(fig)


def test_without_crossed_no_dot_is_crossed():
    fig, ax = plt.subplots()
    plots.bars(ax, ["a"], [2.0], [1.0], [np.array([1.0, 3.0])])
    assert len(_markers(ax, "o")) == 2 and _markers(ax, "x") == []
    plt.close(fig)


def test_a_bars_value_stands_beyond_its_error_bar_and_every_dot():
    """The value's label is not drawn over a dot that lies past the error bar's end, above the
    baseline or below it."""
    fig, ax = plt.subplots()
    plots.bars(ax, ["up", "down", "tight"], [1.02, 0.98, 1.01], [0.005, 0.005, 0.005],
               [np.array([1.0, 1.04]), np.array([0.99, 0.95, np.nan]), np.array([1.008, 1.012])],
               baseline=1.0, value_fmt="{:.3f}")
    at = {t.get_text(): t.xy[1] for t in ax.texts}
    plt.close(fig)
    assert at["1.020"] == 1.04 and at["0.980"] == 0.95
    assert at["1.010"] == pytest.approx(1.015)     # the error bar's end, past both dots


def test_reference_marks_draw_only_finite_values():
    fig, ax = plt.subplots()
    plots.reference_marks(ax, [0, 1, 2], [0.99, np.nan, 0.98], [0.01, 0.02, np.nan], width=0.5)
    lines = [seg for coll in ax.collections if hasattr(coll, "get_segments") for seg in coll.get_segments()]
    means = sorted(float(seg[0][1]) for seg in lines if len(seg) == 2 and seg[0][1] == seg[1][1])
    assert means == [0.98, 0.99]                    # one dashed line each, none for the NaN mean
    spans = sorted((float(seg[0][0]), float(seg[1][0])) for seg in lines if len(seg) == 2)
    assert (-0.25, 0.25) in spans and (1.75, 2.25) in spans
    plt.close(fig)
