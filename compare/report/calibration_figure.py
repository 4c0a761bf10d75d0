"""The mu(I) calibration figure: the DEM cells the fit used (DIR/calibration/cells.csv), their
binned medians, the fitted mu(I) and the case's (literature) mu(I), on a logarithmic I axis. Both
curves are calibration.json's "curves", evaluated by siloflow: the model is not recomputed here."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from plotkit import Figure, fmt, plt, save
from siloflow_io import num, value_err

FILE = "fig_mu_of_I.png"


def read_cells(path: Path) -> dict[str, np.ndarray] | None:
    """cells.csv (I, mu, mu_stderr, source); None when absent, empty or unreadable."""
    if not path.is_file():
        return None
    try:
        data = np.genfromtxt(path, delimiter=",", names=True, dtype=float)
    except (OSError, ValueError):
        return None
    if data.size == 0 or data.dtype.names is None or not {"I", "mu"} <= set(data.dtype.names):
        return None
    data = np.atleast_1d(data)
    return {n: np.asarray(data[n], float) for n in data.dtype.names}


def binned_medians(I: np.ndarray, mu: np.ndarray, per_decade: int = 5):
    """Median and interquartile range of mu in logarithmic I bins with at least 10 cells."""
    lo = math.floor(np.log10(I.min()) * per_decade) / per_decade
    hi = math.ceil(np.log10(I.max()) * per_decade) / per_decade
    edges = 10.0 ** np.arange(lo, hi + 1e-9, 1.0 / per_decade)
    centres, med, q1, q3 = [], [], [], []
    for a, b in zip(edges[:-1], edges[1:]):
        sel = (I >= a) & (I < b)
        if sel.sum() >= 10:
            centres.append(math.sqrt(a * b))
            m = mu[sel]
            med.append(np.median(m))
            q1.append(np.percentile(m, 25))
            q3.append(np.percentile(m, 75))
    return np.array(centres), np.array(med), np.array(q1), np.array(q3)


def _curve(curves: dict, name: str) -> np.ndarray | None:
    values = curves.get(name)
    return np.array([num(v) for v in values]) if isinstance(values, list) and values else None


def fig_mu_of_I(cal_dir: Path, calibration: dict | None, out: Path) -> Figure | str:
    """The figure, or a note saying why it was not drawn. The case's mu(I) (calibration.json's
    case_rheology and curves.mu_case) is drawn for comparison when recorded."""
    cells = read_cells(Path(cal_dir) / "cells.csv")
    if not isinstance(calibration, dict):
        return f"mu(I) calibration figure: {Path(cal_dir) / 'calibration.json'} is missing"
    if cells is None:
        return f"mu(I) calibration figure: {Path(cal_dir) / 'cells.csv'} is missing or empty"
    fit = [value_err(calibration, k)[0] for k in ("mu_s", "mu_2", "I0")]
    I, mu = cells["I"], cells["mu"]
    ok = np.isfinite(I) & np.isfinite(mu) & (I > 0)
    I, mu = I[ok], mu[ok]
    src = cells.get("source", np.zeros_like(cells["I"]))[ok]
    if I.size == 0:
        return "mu(I) calibration figure: cells.csv has no finite cells"
    curves = calibration.get("curves") if isinstance(calibration.get("curves"), dict) else {}
    grid, mu_fit, mu_case = _curve(curves, "I"), _curve(curves, "mu_fit"), _curve(curves, "mu_case")
    if grid is None or mu_fit is None:
        return f"mu(I) calibration figure: {Path(cal_dir) / 'calibration.json'} has no curves (rerun siloflow calibrate)"
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    sources = sorted(set(src.astype(int).tolist()))
    names = calibration.get("sources") if isinstance(calibration.get("sources"), list) else []
    cmap = plt.get_cmap("viridis")
    alpha = max(0.05, min(0.5, 300.0 / I.size))
    for k, s in enumerate(sources):
        sel = src.astype(int) == s
        label = None
        if len(sources) > 1:
            label = Path(str(names[s])).parent.parent.name if s < len(names) else f"source {s}"
        ax.scatter(I[sel], mu[sel], s=4, alpha=alpha, lw=0,
                   color=cmap(0.85 * k / max(len(sources) - 1, 1)) if len(sources) > 1 else "0.4", label=label)
    c, m, q1, q3 = binned_medians(I, mu)
    if c.size:
        ax.errorbar(c, m, yerr=[m - q1, q3 - m], fmt="s", color="k", ms=4, capsize=2, lw=0.8,
                    label="median per bin (IQR)", zorder=5)
    if all(math.isfinite(v) for v in fit):
        ax.plot(grid, mu_fit, "C3-", lw=2, zorder=6,
                label=f"fit: mu_s {fmt(fit[0], 3)}, mu_2 {fmt(fit[1], 3)}, I0 {fmt(fit[2], 3)}")
    case = calibration.get("case_rheology") if isinstance(calibration.get("case_rheology"), dict) else {}
    lit = [num(case.get(k)) for k in ("mu_s", "mu_2", "I0")]
    if mu_case is not None and all(math.isfinite(v) for v in lit):
        ax.plot(grid, mu_case, "C0--", lw=1.5, zorder=6,
                label=f"case: mu_s {fmt(lit[0], 3)}, mu_2 {fmt(lit[1], 3)}, I0 {fmt(lit[2], 3)}")
    ax.set_xscale("log")
    ax.set_xlabel("inertial number I")
    ax.set_ylabel(r"$\mu = |\mathrm{dev}\,\sigma| / P$")
    hi = np.percentile(mu, 99.5)
    ax.set_ylim(0, max(1.05 * hi, 1.1 * max([v for v in fit[1:2] + lit[1:2] if math.isfinite(v)] or [hi])))
    ax.legend(loc="upper left", fontsize=7, markerscale=2)
    used, total = calibration.get("cells_used"), calibration.get("cells_total")
    caption = (f"mu(I) calibration: the {used} of {total} DEM cells that pass the selection (dense, "
               "stressed, away from the walls; docs/outputs.md section 7)"
               + (f", coloured by the {len(sources)} points pooled" if len(sources) > 1 else "")
               + ", their median in bins of 1/5 decade with the interquartile range, the fitted mu(I) (red) "
               "and the mu(I) of the case (blue dashed).")
    return Figure(save(fig, Path(out) / FILE), "mu(I) calibration - DEM cells and fits", caption)
