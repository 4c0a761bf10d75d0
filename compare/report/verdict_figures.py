#!/usr/bin/python3
"""Figures of the verdict: the DEM's mass flow rate against D (per fill height) and against H (per
orifice) beside every continuum model run's, from compare/summary.json's "verdict" (written by
siloflow's verdict, compare/calibration/verdict.hpp). Nothing is computed here: the points, values
and errors are the verdict's.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from plotkit import Figure, missing_text, plt, save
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
