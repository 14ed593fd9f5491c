"""Figures in the style of the paper's Figures 10-15, from a few shared helpers.

A figure is a list of :class:`Panel` s, a panel a list of :class:`Series` (lines, dots, points,
stacked bars); :func:`save_figure` draws them with matplotlib's object API
(``matplotlib.figure.Figure`` + the Agg canvas, no pyplot state, no display needed) and writes
one PNG. Maps have their own two: :func:`save_track_figure` (paths and collisions) and
:func:`save_cell_figure` (coloured cells: the judge's map). Nothing here knows about run
folders.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence, Tuple, Union

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

KINDS = ('line', 'scatter', 'points', 'bar')
PANEL_SIZE = (6.4, 3.0)  # inches per panel
DPI = 110
#: A CI band may reach this many times the curves' span beyond them before it is clipped.
BAND_SPAN_LIMIT = 1.0


@dataclass(frozen=True)
class Series:
    """One data series of a panel."""

    #: x values (episode numbers, or category positions 0..n-1 for 'points').
    x: np.ndarray
    #: y values (NaN leaves a gap).
    y: np.ndarray
    #: Legend label ('' for none).
    label: str = ''
    #: CI half-width per point: a band around a 'line', error bars on 'points'.
    half: Optional[np.ndarray] = None
    #: 'line', 'scatter' (one dot per value), 'points' (markers, optional error bars) or
    #: 'bar' (one bar per x, from ``bottom``: stacked bars).
    kind: str = 'line'
    #: Matplotlib colour; None takes the next of the cycle.
    color: Optional[str] = None
    #: Marker of 'points' and 'scatter'.
    marker: str = 'o'
    #: Line width of 'line' (thin for raw curves under a smoothed one).
    width: float = 1.2
    #: Opacity of the line or markers.
    alpha: float = 1.0
    #: Where each bar of a 'bar' series starts (the bars below it when stacked); None: 0.
    bottom: Optional[np.ndarray] = None


@dataclass(frozen=True)
class Panel:
    """One axes: a title, labels, series and reference lines."""

    title: str
    ylabel: str
    series: Tuple[Series, ...]
    xlabel: str = 'episode'
    #: Horizontal reference lines: (y, label), e.g. (2.5, 'v_safe = 2.5 m/s').
    hlines: Tuple[Tuple[float, str], ...] = ()
    #: Vertical reference lines: (x, label), e.g. the episode of convergence.
    vlines: Tuple[Tuple[float, str], ...] = ()
    #: Category names for x positions 0..n-1 (Table 3 chart); None for numeric x.
    xticklabels: Optional[Tuple[str, ...]] = None
    #: y-axis starts at 0 (counts); False for returns.
    y_from_zero: bool = True
    #: 'linear' or 'symlog' (linear below 1, logarithmic above: counts spanning decades).
    yscale: str = 'linear'

    @property
    def band_floor(self) -> Optional[float]:
        """Lowest value a CI band may reach: 0 for counts (``y_from_zero``), else none."""
        return 0.0 if self.y_from_zero else None


def _band(y: np.ndarray, half: np.ndarray,
          floor: Optional[float]) -> Tuple[np.ndarray, np.ndarray]:
    """The CI band's edges; counts (``floor`` 0) cannot go below zero, so neither does it."""
    low, high = y - half, y + half
    if floor is not None:
        low = np.maximum(low, floor)
    return low, high


def _draw_series(ax, s: Series, floor: Optional[float] = None) -> None:
    if s.kind not in KINDS:
        raise ValueError(f'plots: unknown series kind {s.kind!r} (one of {KINDS})')
    x, y = np.asarray(s.x, dtype=float), np.asarray(s.y, dtype=float)
    label = s.label or None
    if s.kind == 'line':
        (line,) = ax.plot(x, y, color=s.color, lw=s.width, alpha=s.alpha, label=label)
        if s.half is not None:
            half = np.asarray(s.half, dtype=float)
            low, high = _band(y, half, floor)
            ax.fill_between(x, low, high, color=line.get_color(), alpha=0.2, lw=0)
    elif s.kind == 'bar':
        ax.bar(x, y, width=0.8, bottom=None if s.bottom is None else np.asarray(s.bottom, float),
               color=s.color, alpha=s.alpha, label=label)
    elif s.kind == 'scatter':
        ax.scatter(x, y, s=7, color=s.color, marker=s.marker, alpha=s.alpha, lw=0, label=label)
    else:
        yerr = None if s.half is None else np.nan_to_num(np.asarray(s.half, dtype=float))
        ax.errorbar(x, y, yerr=yerr, fmt=s.marker, color=s.color, ms=7, capsize=4,
                    alpha=s.alpha, mfc='none' if s.marker in ('s', 'D') else None, label=label)


def _span(values: Sequence[np.ndarray]) -> Optional[Tuple[float, float]]:
    finite = [v[np.isfinite(v)] for v in values]
    finite = [v for v in finite if v.size]
    if not finite:
        return None
    return min(v.min() for v in finite), max(v.max() for v in finite)


def _limit_bands(ax, panel: Panel) -> None:
    """Keep the curves readable when CI bands are far wider than the curves (few trials):
    limit the y-axis to the curves +/- BAND_SPAN_LIMIT times their span, and say so."""
    banded = [s for s in panel.series if s.kind == 'line' and s.half is not None]
    if not banded:
        return
    lines = _span([np.asarray(s.y, dtype=float) for s in panel.series])
    bands = _span([edge for s in banded for edge in _band(
        np.asarray(s.y, dtype=float), np.asarray(s.half, dtype=float), panel.band_floor)])
    if lines is None or bands is None:
        return
    span = max(lines[1] - lines[0], 1e-9 + 0.1 * abs(lines[1]))
    low, high = lines[0] - BAND_SPAN_LIMIT * span, lines[1] + BAND_SPAN_LIMIT * span
    if bands[0] < low or bands[1] > high:
        ax.set_ylim(max(low, bands[0]), min(high, bands[1]))
        ax.text(0.99, 0.98, '95 % CI band clipped', transform=ax.transAxes, ha='right',
                va='top', fontsize=7, color='0.4')


def draw_panel(ax, panel: Panel) -> None:
    """Draw one panel on a matplotlib axes."""
    for series in panel.series:
        _draw_series(ax, series, panel.band_floor)
    _limit_bands(ax, panel)
    if panel.xticklabels is None:
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    for y, text in panel.hlines:
        ax.axhline(y, color='tab:red', ls='--', lw=1.0, label=text or None)
    for x, text in panel.vlines:
        ax.axvline(x, color='0.3', ls=':', lw=1.2, label=text or None)
    if not any(np.size(s.y) for s in panel.series):
        ax.text(0.5, 0.5, 'no data', transform=ax.transAxes, ha='center', va='center',
                color='0.4')
    if panel.xticklabels is not None:
        ax.set_xticks(range(len(panel.xticklabels)), panel.xticklabels)
    if panel.yscale == 'symlog':
        ax.set_yscale('symlog', linthresh=1.0)
    if panel.y_from_zero:
        ax.set_ylim(bottom=0)
    ax.set_title(panel.title, fontsize=10)
    ax.set_xlabel(panel.xlabel)
    ax.set_ylabel(panel.ylabel)
    ax.grid(True, color='0.9', lw=0.6)
    if ax.get_legend_handles_labels()[1]:
        ax.legend(fontsize=8, loc='best', framealpha=0.8)


def save_figure(path: Union[str, Path], panels: Sequence[Panel], title: str = '',
                ncols: int = 1, sharey: bool = False) -> Path:
    """Draw ``panels`` in a grid of ``ncols`` columns and write a PNG to ``path``."""
    if not panels:
        raise ValueError(f'plots: {path}: a figure needs at least one panel')
    path = Path(path)
    ncols = max(1, min(ncols, len(panels)))
    nrows = -(-len(panels) // ncols)
    fig = Figure(figsize=(PANEL_SIZE[0] * ncols, PANEL_SIZE[1] * nrows + (0.4 if title else 0)),
                 dpi=DPI, layout='constrained')
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False, sharey=sharey).ravel()
    for ax, panel in zip(axes, panels):
        draw_panel(ax, panel)
    for ax in axes[len(panels):]:
        ax.set_visible(False)
    return _save(fig, path, title)


def _save(fig, path: Path, title: str) -> Path:
    """Title the figure (if any) and write it as PNG to path, making its folder."""
    if title:
        fig.suptitle(title, fontsize=11)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format='png')
    return path


# ----------------------------------------------------------------------------- the track


@dataclass(frozen=True)
class MapLayout:
    """What a track figure draws under the path: the map's size, walls, goal and start [m]."""

    #: (width, height) of the map; the figure's extent.
    size: Tuple[float, float]
    #: Inner walls as (x0, y0, x1, y1) rectangles.
    walls: Tuple[Tuple[float, float, float, float], ...] = ()
    #: Goal region (x0, y0, x1, y1), or None.
    goal: Optional[Tuple[float, float, float, float]] = None
    #: Start (x, y), or None.
    start: Optional[Tuple[float, float]] = None


@dataclass(frozen=True)
class TrackPanel:
    """One episode on the map: its path and its collisions, each with its impact speed."""

    title: str
    #: The UAV's position at every tick of the episode [m].
    x: np.ndarray
    y: np.ndarray
    #: Where each collision is marked (the position at the end of its interval) [m].
    hit_x: np.ndarray
    hit_y: np.ndarray
    #: Impact speed of each collision [m/s].
    hit_speed: np.ndarray


def _draw_map(ax, layout: MapLayout) -> None:
    from matplotlib.patches import Rectangle
    width, height = layout.size
    ax.add_patch(Rectangle((0, 0), width, height, fill=False, ec='0.2', lw=2.0))
    for x0, y0, x1, y1 in layout.walls:
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color='0.55', lw=0))
    if layout.goal is not None:
        x0, y0, x1, y1 = layout.goal
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color='tab:green', alpha=0.35,
                               lw=0, label='goal'))
    if layout.start is not None:
        ax.plot(*layout.start, marker='^', ms=9, color='tab:blue', ls='none', label='start')
    ax.set_xlim(-0.3, width + 0.3)
    ax.set_ylim(-0.3, height + 0.3)


def save_track_figure(path: Union[str, Path], layout: MapLayout, panels: Sequence[TrackPanel],
                      title: str = '', v_safe: float = 2.5, v_max: float = 3.0) -> Path:
    """Draw each episode's path on the map, one panel per episode side by side, with every
    collision a dot coloured by its impact speed (0 to ``v_max``; ringed at or above
    ``v_safe``), and write one PNG to ``path``."""
    if not panels:
        raise ValueError(f'plots: {path}: a track figure needs at least one episode')
    path = Path(path)
    side = 4.6
    fig = Figure(figsize=(side * len(panels) + 1.0, side + (0.5 if title else 0.2)), dpi=DPI,
                 layout='constrained')
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(panels), squeeze=False).ravel()
    dots = None
    for ax, panel in zip(axes, panels):
        _draw_map(ax, layout)
        ax.plot(panel.x, panel.y, color='tab:blue', lw=0.9, alpha=0.75, label='path')
        if len(panel.x):
            ax.plot(panel.x[-1], panel.y[-1], marker='o', ms=6, color='k', ls='none',
                    label='end')
        speed = np.asarray(panel.hit_speed, dtype=float)
        fast = speed >= v_safe
        dots = ax.scatter(panel.hit_x, panel.hit_y, c=speed, cmap='plasma', vmin=0.0,
                          vmax=v_max, s=26, lw=0, zorder=3, label='collision')
        if np.any(fast):
            ax.scatter(np.asarray(panel.hit_x)[fast], np.asarray(panel.hit_y)[fast], s=70,
                       facecolors='none', edgecolors='k', lw=0.9, zorder=4,
                       label=f'v >= {v_safe:g} m/s')
        ax.set_aspect('equal')
        ax.set_title(panel.title, fontsize=9)
        ax.set_xlabel('x [m]')
        ax.set_ylabel('y [m]')
    handles = {}
    for ax in axes:  # one legend for every panel, below them, off the map
        for handle, label in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(label, handle)
    fig.legend(handles.values(), handles.keys(), loc='outside lower center', ncols=len(handles),
               fontsize=8, frameon=False)
    bar = fig.colorbar(dots, ax=list(axes), shrink=0.85, pad=0.01)
    bar.set_label('impact speed [m/s]')
    bar.ax.axhline(v_safe, color='k', lw=1.0)
    return _save(fig, path, title)


# ----------------------------------------------------------------------------- cells on the map


@dataclass(frozen=True)
class CellPanel:
    """Square cells on the map, each coloured by a value in (0, 1] (the judge's map)."""

    title: str
    #: Lower left corners of the cells [m].
    x: np.ndarray
    y: np.ndarray
    value: np.ndarray
    #: Side length of the cells [m].
    cell: float = 1.0


def save_cell_figure(path: Union[str, Path], layout: MapLayout, panels: Sequence[CellPanel],
                     ncols: int, title: str = '', label: str = '', vmin: float = 1e-3) -> Path:
    """Draw each panel's cells over the map in a grid of ``ncols`` columns, coloured on a log
    scale from ``vmin`` to 1 (one colour bar, ``label``), and write one PNG to ``path``."""
    from matplotlib.colors import LogNorm
    from matplotlib.patches import Rectangle
    if not panels:
        raise ValueError(f'plots: {path}: a cell figure needs at least one panel')
    path = Path(path)
    ncols = max(1, min(ncols, len(panels)))
    nrows = -(-len(panels) // ncols)
    side = 4.2
    fig = Figure(figsize=(side * ncols + 1.0, side * nrows + (0.5 if title else 0.2)), dpi=DPI,
                 layout='constrained')
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    norm = LogNorm(vmin=vmin, vmax=1.0)
    from matplotlib import colormaps
    cmap = colormaps['viridis']
    mappable = None
    for ax, panel in zip(axes, panels):
        for x0, y0, value in zip(panel.x, panel.y, panel.value):
            ax.add_patch(Rectangle((x0, y0), panel.cell, panel.cell, lw=0,
                                   color=cmap(norm(max(float(value), vmin)))))
        _draw_map(ax, layout)
        mappable = ax.scatter([], [], c=[], cmap=cmap, norm=norm)
        ax.set_aspect('equal')
        ax.set_title(panel.title, fontsize=9)
        ax.set_xlabel('x [m]')
        ax.set_ylabel('y [m]')
        if not len(panel.x):
            ax.text(0.5, 0.5, 'no decisions', transform=ax.transAxes, ha='center',
                    va='center', color='0.4')
    for ax in axes[len(panels):]:
        ax.set_visible(False)
    bar = fig.colorbar(mappable, ax=list(axes[:len(panels)]), shrink=0.85, pad=0.01)
    bar.set_label(label)
    return _save(fig, path, title)
