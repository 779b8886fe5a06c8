"""Shared plotting helpers of the figure notebooks (``notebooks/*.ipynb``).

Only drawing and file writing: every number comes from :mod:`reflexlib.analysis` and friends.
Figures are saved as PNG (150 dpi) and PDF under one base name; tables as CSV. Everything here
copes with missing data: :func:`placeholder` and :func:`note` write on a figure what is missing
instead of failing.

Importing this module selects matplotlib's non-interactive Agg backend.
"""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

__all__ = ["DPI", "reference_marks", "save_figure", "save_image_figure", "write_table", "placeholder",
           "placeholder_figure", "note", "footnote", "bars", "A_colors", "VARIANT_COLORS", "VARIANT_LABELS",
           "speed_colors", "legend_patches", "show_image", "fmt_num"]

DPI = 150

#: The paper's colours for the circuit substitutions (Fig 14: cyan, olive, pink, purple).
VARIANT_COLORS = {"base": "0.55", "circuit1": "tab:cyan", "circuit2": "tab:olive",
                  "circuits12": "tab:pink", "all": "tab:purple"}
VARIANT_LABELS = {"base": "A = 1 (base)", "circuit1": "circuit 1", "circuit2": "circuit 2",
                  "circuits12": "circuits 1&2", "all": "all 56"}


def _display(obj) -> None:
    try:
        from IPython.display import display
    except ImportError:      # plain Python: nothing to show
        return
    display(obj)


def show_image(path, width: int | None = None) -> None:
    """Embed an image file in the notebook output (no-op outside IPython)."""
    try:
        from IPython.display import Image
    except ImportError:
        return
    if Path(path).exists():
        _display(Image(filename=str(path), width=width))


def save_figure(fig, figures_dir, name: str, *, show: bool = True) -> None:
    """Save ``fig`` as ``{figures_dir}/{name}.png`` (150 dpi) and ``.pdf``, close it and embed
    the PNG in the notebook. Returns nothing, so that a cell ending with it shows only the figure
    (a returned path would print this machine's absolute path into the executed notebook)."""
    d = Path(figures_dir)
    d.mkdir(parents=True, exist_ok=True)
    paths = [d / f"{name}.png", d / f"{name}.pdf"]
    fig.savefig(paths[0], dpi=DPI, bbox_inches="tight")
    fig.savefig(paths[1], bbox_inches="tight")
    plt.close(fig)
    if show:
        show_image(paths[0])


def save_image_figure(img, figures_dir, name: str, *, show: bool = True) -> None:
    """An RGB image (e.g. rendered snapshots) as ``{name}.png`` at its own pixels and a
    ``{name}.pdf`` holding it (nothing returned, as for :func:`save_figure`)."""
    from PIL import Image
    d = Path(figures_dir)
    d.mkdir(parents=True, exist_ok=True)
    img = np.asarray(img, dtype=np.uint8)[..., :3]
    png, pdf = d / f"{name}.png", d / f"{name}.pdf"
    Image.fromarray(img).save(png)
    h, w = img.shape[:2]
    fig = plt.figure(figsize=(w / DPI, h / DPI))
    ax = fig.add_axes([0, 0, 1, 1])
    ax.imshow(img)
    ax.set_axis_off()
    fig.savefig(pdf, dpi=DPI)
    plt.close(fig)
    if show:
        show_image(png)


def write_table(df: pd.DataFrame, tables_dir, name: str, *, show: bool = True,
                index: bool = False) -> None:
    """``df`` as ``{tables_dir}/{name}`` (CSV, name with suffix), shown in the notebook (nothing
    returned, as for :func:`save_figure`)."""
    d = Path(tables_dir)
    d.mkdir(parents=True, exist_ok=True)
    p = d / name
    df.to_csv(p, index=index)
    if show:
        _display(df)


def placeholder(ax, text: str, *, fontsize: float = 10) -> None:
    """Blank ``ax`` and write ``text`` (why there is nothing to draw) in its middle."""
    ax.set_xticks([])
    ax.set_yticks([])
    for s in ax.spines.values():
        s.set_color("0.8")
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, wrap=True,
            fontsize=fontsize, color="0.3")


def placeholder_figure(text: str, title: str | None = None, figsize=(7, 3)):
    """A figure that only says why it is empty."""
    fig, ax = plt.subplots(figsize=figsize)
    placeholder(ax, text)
    if title:
        ax.set_title(title)
    return fig


def note(ax, text: str, *, loc: str = "upper left", fontsize: float = 7, color="tab:red") -> None:
    """A small boxed remark in a corner of ``ax`` (missing curves, fallen gaits, ...)."""
    x = 0.02 if "left" in loc else 0.98
    y = 0.98 if "upper" in loc else 0.02
    ax.text(x, y, text, transform=ax.transAxes, ha="left" if "left" in loc else "right",
            va="top" if "upper" in loc else "bottom", fontsize=fontsize, color=color,
            bbox=dict(boxstyle="round,pad=0.25", fc="white", ec=color, alpha=0.85, lw=0.6),
            zorder=10)


def footnote(ax, text: str, *, y: float = -0.16, fontsize: float = 6.5, color="0.25") -> None:
    """A remark under ``ax`` (below its tick labels; ``y`` in axes fractions)."""
    ax.text(0.0, y, text, transform=ax.transAxes, ha="left", va="top", fontsize=fontsize,
            color=color, wrap=True)


def fmt_num(x, nd: int = 3) -> str:
    try:
        x = float(x)
    except (TypeError, ValueError):
        return str(x)
    return "n/a" if not math.isfinite(x) else f"{x:.{nd}f}"


def bars(ax, labels, means, stds=None, points=None, colors=None, *, baseline: float | None = None,
         width: float = 0.7, positions=None, value_fmt: str | None = "{:.4f}",
         missing: str = "n/a", crossed=None) -> None:
    """Bars of ``means`` ± ``stds`` with the per-dataset values as dots (``points``: a list of
    arrays, one per bar). NaN bars are drawn as an empty outline marked ``missing``.
    ``baseline``: bars start there (e.g. 1 for relative ∫CoT) and a line marks it. ``crossed``:
    per bar, a boolean array beside its ``points``; those dots get a cross (e.g. the values a
    verdict leaves out)."""
    n = len(labels)
    x = np.arange(n) if positions is None else np.asarray(positions, float)
    means = np.asarray(means, float)
    stds = np.full(n, np.nan) if stds is None else np.asarray(stds, float)
    colors = colors or ["tab:blue"] * n
    b0 = 0.0 if baseline is None else baseline
    for i in range(n):
        p = np.asarray(points[i], float) if points is not None and i < len(points) else np.zeros(0)
        finite = np.isfinite(p)
        shown = p[finite]
        if np.isfinite(means[i]):
            ax.bar(x[i], means[i] - b0, width, bottom=b0, color=colors[i], edgecolor="k", lw=0.5)
            if np.isfinite(stds[i]):
                ax.errorbar(x[i], means[i], yerr=stds[i], color="k", capsize=3, lw=0.8)
            if value_fmt:     # beyond the error bar's end and every dot, on the bar's side of the baseline
                side = 1.0 if means[i] >= b0 else -1.0
                top = side * max(side * means[i] + (stds[i] if np.isfinite(stds[i]) else 0),
                                 *(side * shown))
                ax.annotate(value_fmt.format(means[i]), (x[i], top),
                            xytext=(0, 3 if side > 0 else -9), textcoords="offset points",
                            ha="center", fontsize=6)
        else:
            ax.annotate(missing, (x[i], b0), xytext=(0, 3), textcoords="offset points",
                        ha="center", fontsize=7, color="0.4")
        if shown.size:
            cross = (np.zeros(p.size, bool) if crossed is None or i >= len(crossed)
                     else np.asarray(crossed[i], bool))[finite]
            jitter = np.linspace(-0.12, 0.12, shown.size) if shown.size > 1 else np.zeros(1)
            ax.plot(x[i] + jitter * width, shown, "o", ms=3.5, mfc="white", mec="k", mew=0.7, zorder=5)
            if cross.any():
                ax.plot(x[i] + jitter[cross] * width, shown[cross], "x", ms=3.5, color="k", mew=0.8,
                        zorder=6)
    if baseline is not None:
        ax.axhline(baseline, color="k", lw=0.6)
        if not np.isfinite(means).any():
            ax.set_ylim(baseline - 0.02 * (abs(baseline) or 1), baseline + 0.02 * (abs(baseline) or 1))
    ax.set_xticks(x)
    ax.set_xticklabels(labels)
    if n:
        ax.set_xlim(x.min() - 0.5 - width / 2, x.max() + 0.5 + width / 2)


def reference_marks(ax, positions, means, stds=None, *, width: float = 0.7, color="k") -> None:
    """Another run's values over bars at ``positions`` (e.g. the paper's): a dashed line at each
    mean across the bar's ``width`` and a hatched band of ± its std. NaN means draw nothing."""
    x = np.asarray(positions, float)
    means = np.asarray(means, float)
    stds = np.full(len(x), np.nan) if stds is None else np.asarray(stds, float)
    for xi, m, s in zip(x, means, stds):
        if not np.isfinite(m):
            continue
        if np.isfinite(s) and s > 0:
            ax.fill_between([xi - width / 2, xi + width / 2], m - s, m + s, facecolor="none",
                            edgecolor=color, hatch="////", lw=0, alpha=0.5, zorder=3)
        ax.hlines(m, xi - width / 2, xi + width / 2, colors=color, linestyles="--", lw=1.0, zorder=4)


def legend_patches(ax, colors: dict, labels: dict | None = None, *, reference: str | None = None, **kw):
    """A legend of filled boxes: ``colors`` {key: colour}, ``labels`` {key: text}; with
    ``reference``, an entry of that text for :func:`reference_marks`."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    handles = [Patch(facecolor=c, edgecolor="k", lw=0.5, label=(labels or {}).get(k, str(k)))
               for k, c in colors.items()]
    if reference:
        handles.append(Line2D([], [], color="k", ls="--", lw=1.0, label=reference))
    return ax.legend(handles=handles, **kw)


def A_colors(As) -> dict:
    """A colour per A value (viridis, dark = A = 1, bright = largest)."""
    As = list(As)
    cmap = plt.get_cmap("viridis")
    k = max(len(As) - 1, 1)
    return {a: cmap(0.9 * i / k) for i, a in enumerate(As)}


def speed_colors(speeds, cmap: str = "coolwarm") -> dict:
    """A colour per speed (target) value, slow = blue, fast = red."""
    speeds = sorted(set(float(v) for v in speeds))
    cm = plt.get_cmap(cmap)
    if len(speeds) == 1:
        return {speeds[0]: cm(0.0)}
    lo, hi = speeds[0], speeds[-1]
    return {v: cm((v - lo) / (hi - lo)) for v in speeds}
