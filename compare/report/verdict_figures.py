#!/usr/bin/python3
"""Figures of the verdict (compare/summary.json's "verdict", written by siloflow's verdict,
compare/calibration/verdict.hpp):
  * the DEM's mass flow rate against D (per fill height) and against H (per orifice) beside every
    continuum model run's (the verdict's points, values and errors);
  * every run's model mu(I) and Phi(I) (the verdict's runs[].curves, sampled by the model's own C++
    code, continuum/rheology_curves.hpp) over the DEM's flowing cells (a calibration's cells.csv);
  * the granular fluidity g of the DEM (dem/fields.h5 gammadot_over_mu) beside each run that has a
    fields file (the nonlocal model's solved `fluidity`, a local model's gammadot_over_mu).
Nothing is computed here.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

import calibration_figure
from matplotlib.colors import LogNorm
from plotkit import Figure, finite_range, fmt, missing_text, plt, save
from siloflow_io import value_err

NAME = "verdict_mass_flow_rate.png"


def _series(run: dict, axis: str, fixed: str) -> dict[float, list[tuple[float, float, float, float, float]]]:
    """{fixed value: [(x, dem, dem_err, continuum, continuum_err)]} of a run's points."""
    out: dict[float, list] = {}
    for p in run.get("points", []):
        q = p.get("mass_flow_rate") or {}
        dv, de = value_err(q, "dem")
        cv, _ = value_err(q, "continuum")
        ce = (q.get("continuum") or {}).get("discretisation_error")
        out.setdefault(float(p.get(fixed, np.nan)), []).append(
            (float(p.get(axis, np.nan)), dv, de, cv, float(ce) if isinstance(ce, (int, float)) else np.nan))
    return out


def verdict_figure(verdict: dict | None, out: Path) -> tuple[list[Figure], list[str]]:
    runs = verdict.get("runs", []) if isinstance(verdict, dict) else []
    if not runs:
        return [], []
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    # Only the directions along which some fill height (or orifice) has two or more points.
    panels = [(axis, fixed, xlabel) for axis, fixed, xlabel in
              (("orifice", "fill_height", "orifice D / d"), ("fill_height", "orifice", "fill height H / d"))
              if any(len(p) >= 2 for r in runs for p in _series(r, axis, fixed).values())]
    if not panels:
        return [], ["verdict figure not drawn: no orifice or fill height has two or more points"]
    fig, axes = plt.subplots(1, len(panels), figsize=(6 * len(panels), 4.6), squeeze=False)
    axes = axes[0]
    cmap = plt.get_cmap("tab10")
    notes: list[str] = []
    for ax, (axis, fixed, xlabel) in zip(axes, panels):
        drawn = False
        dem_done: set[float] = set()
        for n, run in enumerate(runs):
            for f, pts in sorted(_series(run, axis, fixed).items()):
                if len(pts) < 2:
                    continue
                pts.sort()
                a = np.array(pts, float)
                if f not in dem_done and np.isfinite(a[:, 1]).any():
                    ax.errorbar(a[:, 0], a[:, 1], yerr=np.nan_to_num(a[:, 2]), color="k", marker="o", ls="-",
                                capsize=2, label=f"DEM ({fixed} {f:g})")
                    dem_done.add(f)
                if np.isfinite(a[:, 3]).any():
                    ax.errorbar(a[:, 0], a[:, 3], yerr=np.nan_to_num(a[:, 4]), color=cmap(n % 10), marker="s",
                                mfc="white", ls="--", capsize=2, label=f"{run.get('label')} ({fixed} {f:g})")
                    drawn = True
        if not drawn:
            missing_text(ax, f"no run has two or more points along {axis}")
            notes.append(f"m_f against {axis}: fewer than two points of one {fixed}")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(r"$m_f$ / $\rho g^{1/2} d^{3/2}$")
    handles, labels = [], []
    for ax in axes:
        h, lab = ax.get_legend_handles_labels()
        handles += h
        labels += lab
    if handles:
        fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=2, fontsize=8)
    fig.tight_layout()
    return [Figure(save(fig, out / NAME), "Mass flow rate: DEM and every continuum run",
                   "m_f against D (one line per fill height) and against H (one line per orifice), where there are "
                   "two or more points, "
                   "the DEM solid with its standard errors, each continuum run (the verdict's runs: case "
                   "parameters, cell- and discharge-calibrated) dashed with its discretisation error.",
                   notes)], []


# ---- the model curves over the DEM's cells ------------------------------------------------------

CURVES_NAME = "verdict_mu_phi_of_I.png"
FLUIDITY_NAME = "verdict_fluidity.png"


def cells_file(base: Path, runs: list[dict]) -> Path | None:
    """The DEM's flowing cells as a calibration wrote them (nothing is re-extracted here): the first
    of DIR/calibration/MODEL/cells/cells.csv for the verdict's models, then for any model, then
    DIR/calibration/cells.csv (the plain mu(I) calibration's: I and mu only)."""
    cal = Path(base) / "calibration"
    models = sorted({str(r.get("model")) for r in runs if r.get("model")})
    others = sorted(p.parent.parent.name for p in cal.glob("*/cells/cells.csv"))
    for m in models + [m for m in others if m not in models]:
        if (cal / m / "cells" / "cells.csv").is_file():
            return cal / m / "cells" / "cells.csv"
    return cal / "cells.csv" if (cal / "cells.csv").is_file() else None


def _curve_arrays(run: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    c = run.get("curves")
    if not isinstance(c, dict) or not isinstance(c.get("I"), list):
        return None
    return tuple(np.array([np.nan if v is None else float(v) for v in c.get(k) or []], float)
                 for k in ("I", "mu", "phi"))


def curves_figure(verdict: dict | None, base: Path, out: Path) -> tuple[list[Figure], list[str]]:
    """mu(I) and Phi(I) of every verdict run (its "curves", sampled by siloflow from the model's own
    code) over the DEM's flowing cells (a calibration's cells.csv)."""
    runs = verdict.get("runs", []) if isinstance(verdict, dict) else []
    if not runs:
        return [], []
    notes: list[str] = []
    path = cells_file(base, runs)
    cells = calibration_figure.read_cells(path) if path is not None else None
    if path is None:
        notes.append(f"no DEM cells under {Path(base) / 'calibration'}: run `siloflow calibrate {base} --model M "
                     "--target cells` to write calibration/M/cells/cells.csv (the curves are drawn alone)")
    elif cells is None:
        notes.append(f"{path} is empty or unreadable: the curves are drawn alone")
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
    for ax, key, ylabel in ((axes[0], "mu", r"$\mu = |\mathrm{dev}\,\sigma| / P$"),
                            (axes[1], "phi", r"packing fraction $\phi$")):
        I = cells.get("I") if cells is not None else None
        y = cells.get(key) if cells is not None else None
        if I is not None and y is not None:
            ok = np.isfinite(I) & np.isfinite(y) & (I > 0)
            if ok.any():
                alpha = max(0.05, min(0.5, 300.0 / ok.sum()))
                ax.scatter(I[ok], y[ok], s=4, lw=0, color="0.55", alpha=alpha,
                           label=f"DEM cells ({int(ok.sum())})")
                c, m, q1, q3 = calibration_figure.binned_medians(I[ok], y[ok])
                if c.size:
                    ax.errorbar(c, m, yerr=[m - q1, q3 - m], fmt="s", color="k", ms=4, capsize=2, lw=0.8,
                                label="DEM median per bin (IQR)", zorder=5)
        elif cells is not None:
            notes.append(f"{path} has no {key} column: no DEM cells in the {key}(I) panel")
        drawn = False
        for n, run in enumerate(runs):
            arr = _curve_arrays(run)
            if arr is None:
                continue
            ax.plot(arr[0], arr[1 if key == "mu" else 2], color=plt.get_cmap("tab10")(n % 10),
                    ls=("-", "--", "-.", ":")[n % 4], lw=1.8, zorder=6, label=str(run.get("label")))
            drawn = True
        if not drawn and not ax.collections:
            missing_text(ax, "no run has model curves and there are no DEM cells")
        ax.set_xscale("log")
        ax.set_xlabel("inertial number I")
        ax.set_ylabel(ylabel)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize=7, markerscale=2)
    # mu: the cells' bulk and the curves over the cells' I range (I <= 1 without cells), not the
    # cells' outliers nor a linear law's growth at large I.
    have_mu = cells is not None and "mu" in cells and np.isfinite(cells["mu"]).any()
    tops = [np.nanpercentile(cells["mu"], 99.5)] if have_mu else []
    i_max = np.nanmax(cells["I"]) if have_mu else 1.0
    for a in filter(None, map(_curve_arrays, runs)):
        sel = (a[0] <= i_max) & np.isfinite(a[1])
        if sel.any():
            tops.append(np.max(a[1][sel]))
    if tops:
        axes[0].set_ylim(0, 1.15 * max(tops))
    for run in runs:
        if _curve_arrays(run) is None:
            why = run.get("curves_error") or "not in the verdict (written before siloflow sampled them: rerun the command that wrote it)"
            notes.append(f"{run.get('label')}: no model curves ({why})")
    fig.tight_layout()
    cells_text = (f"the DEM's flowing cells of {path} (grey, with the median per 1/5 decade and its interquartile "
                  "range; the selection of docs/physics.md section 12.1)" if cells is not None else "no DEM cells")
    return [Figure(save(fig, Path(out) / CURVES_NAME), "Model friction mu(I) and packing fraction Phi(I) over the DEM's cells",
                   "Each verdict run's mu(I) and Phi(I) as its model computes them (RheologyModel::friction and "
                   "packing_fraction with the run's parameters, sampled by siloflow at I = 1e-4 to 10: the verdict's "
                   "runs[].curves; an incompressible model's Phi is its constant bulk density; the nonlocal model's "
                   "mu(I) is its local law mu_s + b I), over " + cells_text + ". mu and phi are dimensionless, "
                   "I = gammadot d / sqrt(P / rho).", notes)], []


# ---- the fluidity fields side by side ----------------------------------------------------------

SIDE_OF_KIND = {"case": "continuum", "sweep_calibrated": "continuum_calibrated"}


def _fluidity_point(verdict: dict, results: dict) -> tuple[str, object] | None:
    """The largest orifice (then the largest fill height) among the verdict's points with DEM
    fields: the flow the fluidity resolves best."""
    best = None
    for p in (verdict.get("runs") or [{}])[0].get("points", []):
        res = results.get(p.get("point"))
        dem = res.sides.get("dem") if res is not None else None
        if dem is None or dem.fields is None:
            continue
        key = (float(p.get("orifice") or np.nan), float(p.get("fill_height") or np.nan))
        if best is None or key > best[0]:
            best = (key, p.get("point"), res)
    return None if best is None else (best[1], best[2])


def fluidity_figure(verdict: dict | None, results: dict, out: Path) -> tuple[list[Figure], list[str]]:
    """The DEM's granular fluidity g = gammadot / mu (its fields file's gammadot_over_mu) beside
    each verdict run that has fields: the nonlocal model's solved `fluidity`, a local model's
    gammadot_over_mu. `results` maps the verdict's point names to their loaded Result."""
    import figures as single  # the field-map helper of the result figures

    runs = verdict.get("runs", []) if isinstance(verdict, dict) else []
    if not runs:
        return [], []
    chosen = _fluidity_point(verdict, results)
    if chosen is None:
        return [], ["fluidity figure not drawn: no point of the verdict has DEM fields"]
    name, res = chosen
    notes: list[str] = []
    panels = [("DEM", res.sides["dem"], "gammadot_over_mu")]
    for run in runs:
        side = res.sides.get(SIDE_OF_KIND.get(run.get("kind"), ""))
        if run.get("kind") not in SIDE_OF_KIND:
            notes.append(f"{run.get('label')}: no fields (a calibration's solves are cached as summaries only, "
                         "calibration/MODEL/solves/KEY.json)")
        elif side is None or side.fields is None:
            notes.append(f"{run.get('label')}: no fields file in {SIDE_OF_KIND[run['kind']]}/ of point {name}")
        else:
            field_name = "fluidity" if side.fields.get("fluidity") is not None else "gammadot_over_mu"
            panels.append((str(run.get("label")), side, field_name))
    data = []
    for label, side, field_name in panels:
        g = side.fields.get(field_name)
        if g is None:
            notes.append(f"{label}: {side.name}/{side.fields.path.name} has no '{field_name}' field (written "
                         f"before siloflow derived it: `siloflow reanalyse` adds it)")
        data.append(None if g is None else np.where(g > 0, g, np.nan))
    if all(d is None for d in data):
        return [], notes + ["fluidity figure not drawn: no fields file has the fluidity"]
    lo, hi = finite_range(*[d for d in data if d is not None], lo_q=1.0, hi_q=99.5)
    norm = LogNorm(vmin=max(lo, hi * 1e-4, 1e-8), vmax=max(hi, 1e-7))
    n = len(panels)
    fig = plt.figure(figsize=(3.4 * n + 1.0, 5.2))
    gs = fig.add_gridspec(1, n + 1, width_ratios=[1] * n + [0.06], wspace=0.15)
    im = None
    for k, ((label, side, field_name), d) in enumerate(zip(panels, data)):
        ax = fig.add_subplot(gs[0, k])
        if d is None:
            missing_text(ax, f"{label}: no {field_name}")
            continue
        im = single._map(ax, side.fields, d, left=k == 0, cmap="viridis", norm=norm)
        what = "solved g" if field_name == "fluidity" else r"$\dot\gamma / \mu$"
        ax.set_title("\n".join(textwrap.wrap(label, 32)) + f"\n{what} ({side.name}/)", fontsize=8.5)
    if im is not None:
        fig.colorbar(im, cax=fig.add_subplot(gs[0, n]), label=r"$g$ [$\sqrt{g/d}$] (log scale)")
    return [Figure(save(fig, Path(out) / FLUIDITY_NAME), f"Granular fluidity g: DEM and continuum runs (point {name})",
                   f"The fluidity g = gammadot / mu near the orifice (y <= {single.Y_NEAR:g} d) of point {name} "
                   f"(D = {fmt(res.orifice)}, H = {fmt(res.fill_height)}: the verdict's largest orifice, then "
                   "largest fill height), on one logarithmic scale in sqrt(g/d): the DEM's from its fields "
                   "(gammadot_over_mu of dem/fields.h5, gammadot and mu of the coarse-grained fields), each "
                   "continuum run with a fields file beside it: the nonlocal model's solved fluidity, a local "
                   "model's gammadot_over_mu of its fields resampled onto the DEM's grid. Empty cells: g not "
                   "defined (no stress) or not positive.", notes)], []
