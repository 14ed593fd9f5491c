"""aj_analysis.plots: CI bands of counts stop at zero; returns keep their negative band."""

import numpy as np
import pytest
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure

from aj_analysis.plots import Panel, Series, draw_panel, save_figure


def band_low(y_from_zero: bool) -> float:
    x = np.arange(1, 6, dtype=float)
    series = Series(x, np.array([3.0, 1.0, 0.5, 2.0, 1.0]), 'mean', half=np.full(5, 2.0))
    ax = Figure().add_subplot()
    draw_panel(ax, Panel('collisions', 'collisions', (series,), y_from_zero=y_from_zero))
    (band,) = [c for c in ax.collections if isinstance(c, PolyCollection)]
    return min(float(path.vertices[:, 1].min()) for path in band.get_paths())


def test_a_count_band_stops_at_zero():
    assert band_low(True) == 0.0


def test_a_return_band_may_go_below_zero():
    assert band_low(False) == pytest.approx(0.5 - 2.0)


def test_save_figure_writes_a_png(tmp_path):
    x = np.arange(1, 4, dtype=float)
    path = save_figure(tmp_path / 'f.png', [Panel('t', 'y', (Series(x, x, half=x),))])
    assert path.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
