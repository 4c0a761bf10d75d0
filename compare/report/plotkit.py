"""Shared matplotlib setup for the figure scripts: Agg backend, styles, atomic PNG output, and the
record of each figure written (file, title, caption, notes) that the report embeds."""

from __future__ import annotations

import io
import math
import os
import textwrap
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap  # noqa: E402

from siloflow_io import write_atomically  # noqa: E402

def _dpi() -> float:
    """PNG resolution: 110 dpi, or the environment variable SILOFLOW_FIG_DPI (e.g. 200 for print)."""
    try:
        return max(30.0, float(os.environ.get("SILOFLOW_FIG_DPI", "110")))
    except ValueError:
        return 110.0


plt.rcParams.update({
    "font.size": 10, "axes.titlesize": 10, "axes.labelsize": 10, "legend.fontsize": 8,
    "figure.dpi": 100, "savefig.dpi": _dpi(), "axes.grid": False,
})

# DEM: filled markers with error bars; continuum: lines (or open markers) in the same colour; the
# continuum with the DEM-calibrated mu(I) (where a result has it): dotted, with sparse crosses, so
# it stays apart from the other continuum where the two nearly coincide.
SIDE_STYLE = {
    "dem": {"marker": "o", "ms": 3.5, "ls": "-", "lw": 0.8},
    "continuum": {"marker": "none", "ms": 0, "ls": "--", "lw": 1.6},
    "continuum_calibrated": {"marker": "x", "ms": 3.5, "ls": ":", "lw": 1.6, "markevery": 3},
}
COLOURS = plt.rcParams["axes.prop_cycle"].by_key()["color"]

# The paper's Fig. 3a colours: green quasi-static I < 1e-3, blue dense, red collisional I > 0.1.
I_CMAP = ListedColormap(["#2ca02c", "#1f4fd1", "#d62728"])
I_CMAP.set_bad("#dddddd")
I_NORM = BoundaryNorm([-0.5, 0.5, 1.5, 2.5], I_CMAP.N)
I_LABELS = ["quasi-static\nI < 1e-3", "dense\n1e-3 .. 0.1", "collisional\nI > 0.1"]


def i_regimes(I: np.ndarray) -> np.ndarray:
    """0 quasi-static (I < 1e-3), 1 dense, 2 collisional (I > 0.1), NaN where I is undefined."""
    out = np.where(I > 0.1, 2.0, np.where(I >= 1e-3, 1.0, 0.0))
    return np.where(np.isfinite(I), out, np.nan)


@dataclass
class Figure:
    """One figure written: its file, the title and caption the report shows, and what it lacks."""

    path: Path
    title: str
    caption: str
    notes: list[str] = field(default_factory=list)


def save(fig, path: Path) -> Path:
    """Renders `fig` to PNG and writes it atomically; closes the figure."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", bbox_inches="tight")
    plt.close(fig)
    write_atomically(Path(path), buf.getvalue())
    return Path(path)


def missing_text(ax, text: str) -> None:
    """Blank panel with a note saying what is missing."""
    ax.set_axis_off()
    text = "\n".join(textwrap.wrap(text, 30, break_long_words=True))
    ax.text(0.5, 0.5, text, ha="center", va="center", fontsize=9, color="#a00000",
            transform=ax.transAxes, bbox={"fc": "#fff4f4", "ec": "#a00000"})


def footnote(fig, notes: list[str]) -> None:
    """Prints the figure's notes (missing sides, data sources) under it."""
    if notes:
        fig.text(0.01, -0.01, "\n".join(notes), ha="left", va="top", fontsize=7.5, color="#a00000")


def errorbar(ax, x, y, err=None, side: str = "dem", colour=None, label=None, **kw):
    """DEM as markers with error bars, a continuum side as a line in its style (its error band if any)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    st = dict(SIDE_STYLE.get(side, SIDE_STYLE["dem"]))
    st.update(kw)
    e = None if err is None else np.asarray(err, float)
    if e is not None and not np.isfinite(e).any():
        e = None
    if side in SIDE_STYLE and side != "dem":  # the continuum sides are lines, not measurements
        line, = ax.plot(x, y, color=colour, ls=st["ls"], lw=st["lw"], marker=st["marker"],
                        ms=st["ms"], label=label, mfc="white", markevery=st.get("markevery"))
        if e is not None:
            ax.fill_between(x, y - e, y + e, color=line.get_color(), alpha=0.2, lw=0)
        return line
    cont = ax.errorbar(x, y, yerr=e, color=colour, marker=st["marker"], ms=st["ms"], ls=st["ls"],
                       lw=st["lw"], elinewidth=0.7, capsize=1.5, label=label)
    return cont


def finite_range(*arrays, lo_q=0.0, hi_q=100.0):
    vals = np.concatenate([np.asarray(a, float).ravel() for a in arrays if a is not None] or [np.array([])])
    vals = vals[np.isfinite(vals)]
    if vals.size == 0:
        return 0.0, 1.0
    lo, hi = np.percentile(vals, lo_q), np.percentile(vals, hi_q)
    if not hi > lo:
        hi = lo + (abs(lo) if lo != 0 else 1.0)
    return float(lo), float(hi)


def fmt(v: float, digits: int = 3) -> str:
    return "n/a" if v is None or not math.isfinite(v) else f"{v:.{digits}g}"


def draw_all(makers, args, out: Path, files) -> tuple[list["Figure"], list[str]]:
    """Calls each figure maker with *args and out; returns the figures written and the notes of
    those not drawn, and removes a file of `files` left from an earlier run that was not drawn
    this time (so a stale figure never passes for a current one)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written, skipped = [], []
    for make in makers:
        r = make(*args, out)
        (written if isinstance(r, Figure) else skipped).append(r)
    drawn = {Path(f.path).name for f in written}
    for name in files:
        if name not in drawn and (out / name).exists():
            (out / name).unlink()
    return written, skipped
