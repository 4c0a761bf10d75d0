#!/usr/bin/python3
"""Figures of one siloflow result directory: the paper's Figs. 2-5, continuum beside or over the
DEM, and continuum-minus-DEM difference maps of v_y and pressure.

    figures.py DIR [--out FIGDIR]      (default FIGDIR = DIR/figures)

Writes fig2_velocity.png, fig3_inertial_shear.png, fig4_transition_point.png,
fig5_stress_transition_base.png, outlet_profiles.png and diff_vy_pressure.png (the last only when both sides have
fields). A missing side is drawn as absent and named under the figure; exit code 2 when DIR is not
a result directory.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402

import fieldtools as ft  # noqa: E402
from plotkit import (COLOURS, I_CMAP, I_LABELS, I_NORM, SIDE_STYLE, Figure, draw_all, i_regimes, errorbar,  # noqa: E402
                     finite_range, fmt, footnote, missing_text, plt, save)
from siloflow_io import CALIBRATED, SIDE_SHORT, NotAResultDir, Result, Side, load_result  # noqa: E402

Y_NEAR = 60.0  # the paper shows the region 0 <= y <= 60 d near the orifice
V_LABEL = r"$|v_y|$ [$\sqrt{g d}$]"
S_LABEL = r"$\sigma_{yy}$ [$\rho g d$]"


def _absent_notes(res: Result, needed: str = "fields") -> list[str]:
    notes = []
    for s in res.sides.values():
        if s.fields is None:
            why = "; ".join(s.notes) or "not found"
            notes.append(f"{s.label}: no {needed} shown ({why})")
    return notes


def _cal_caption(res: Result, how: str = "dotted") -> str:
    """The caption's sentence on the calibrated continuum; empty where the result has none, so
    such a figure's caption reads as before."""
    if CALIBRATED not in res.sides:
        return ""
    return f" The continuum with the DEM-calibrated mu(I) (continuum_calibrated/): {how}."


def _case_tag(res: Result) -> str:
    return f"W = {fmt(res.width)}, D = {fmt(res.orifice)}, H = {fmt(res.fill_height)}"


def _near_rows(ff, ymax: float) -> np.ndarray:
    return np.nonzero(ff.y - 0.5 * ff.dy < ymax - 1e-9)[0]


def _map(ax, ff, data, ymax=Y_NEAR, left=True, **kw):
    rows = _near_rows(ff, ymax)
    top = ff.y0 + (rows[-1] + 1) * ff.dy if len(rows) else ff.y0
    im = ax.imshow(data[rows, :], origin="lower", extent=(ff.x0, ff.x0 + ff.nx * ff.dx, ff.y0, top),
                   interpolation="nearest", aspect="equal", **kw)
    ax.set_xlabel("x / d")
    if left:
        ax.set_ylabel("y / d")
    else:
        ax.tick_params(labelleft=False)
    return im


def _central_domain(ax, res: Result, label: bool = True):
    D = res.orifice
    if not math.isfinite(D):
        return
    for x in (-0.5 * D, 0.5 * D):
        ax.axvline(x, color="k", ls="--", lw=1.0)
    if label:
        ax.text(0, 0.98, "central domain", transform=ax.get_xaxis_transform(), ha="center",
                va="top", fontsize=7.5, bbox={"fc": "white", "ec": "none", "alpha": 0.7})


def _mark_xr(ax, xr):
    for k, x in enumerate(xr):
        ax.plot([x], [0.0], marker="^", ms=7, color=COLOURS[k], mec="k", clip_on=False, zorder=5)


def _sides_with(res: Result, name: str) -> list[Side]:
    return [s for s in res.field_sides() if s.fields.get(name) is not None]


def _side_note(side: Side, name: str) -> str:
    return f"{side.label}: field '{name}' missing in {side.name}/{side.fields.path.name}"


# ---- Fig. 2: velocity field and profiles ---------------------------------------------------------

def fig2(res: Result, out: Path) -> Figure | str:
    sides = _sides_with(res, "vy")
    notes = _absent_notes(res) + [_side_note(s, "vy") for s in res.field_sides() if s not in sides]
    if not sides:
        return "Fig. 2 (velocity) not drawn: no side has a vy field. "
    n = len(sides)
    fig = plt.figure(figsize=(3.4 * n + 6.4, 5.6))
    gs = fig.add_gridspec(1, n + 3, width_ratios=[1] * n + [0.07, 0.5, 1.6], wspace=0.2)
    near = [np.abs(s.fields.get("vy"))[_near_rows(s.fields, Y_NEAR), :] for s in sides]
    vmax = finite_range(*near, hi_q=99.5)[1]
    xr = ft.profile_positions(res.orifice)
    first = None
    for k, s in enumerate(sides):
        ax = fig.add_subplot(gs[0, k], sharey=first)
        first = first or ax
        im = _map(ax, s.fields, np.abs(s.fields.get("vy")), left=k == 0, vmin=0, vmax=vmax, cmap="viridis")
        _central_domain(ax, res)
        _mark_xr(ax, xr)
        ax.set_title(f"(a) {s.label}: " + r"$|v_y|$")
    fig.colorbar(im, cax=fig.add_subplot(gs[0, n]), label=V_LABEL)
    ax = fig.add_subplot(gs[0, n + 2])
    for k, x in enumerate(xr):
        for s in sides:
            ff = s.fields
            rows = _near_rows(ff, Y_NEAR)
            v = np.abs(ft.column_at(ff, ff.get("vy"), x))[rows]
            e = ft.column_err_at(ff, ff.err("vy"), x)
            errorbar(ax, ff.y[rows], v, None if e is None else e[rows], side=s.name, colour=COLOURS[k],
                     label=f"{s.label}, $x_R$ = {x:g}")
    ax.set_xlabel("y / d")
    ax.set_ylabel(V_LABEL)
    ax.set_xlim(0, Y_NEAR)
    ax.set_title(r"(b) $|v_y|(y)$ at $x_R$ (triangles on the maps)")
    ax.legend(ncol=1 if n == 1 else 2)
    fig.suptitle(f"Paper Fig. 2: vertical velocity near the orifice ({_case_tag(res)})")
    footnote(fig, notes)
    return Figure(save(fig, out / "fig2_velocity.png"), "Fig. 2 - velocity field and profiles",
                  "(a) |v_y| up to y = 60 d, the central domain |x| < D/2 between the dashed lines; "
                  "(b) |v_y|(y) at three x_R in the central domain (DEM markers with standard "
                  "errors, continuum dashed)." + _cal_caption(res, "its own map, dotted profiles"), notes)


# ---- Fig. 3: inertial number, shear rate, dv_y/dy --------------------------------------------------

def _i_fractions(I: np.ndarray) -> str:
    v = I[np.isfinite(I)]
    if v.size == 0:
        return "no finite I"
    return (f"I>0.1: {100 * np.mean(v > 0.1):.0f}%, dense: {100 * np.mean((v >= 1e-3) & (v <= 0.1)):.0f}%, "
            f"I<1e-3: {100 * np.mean(v < 1e-3):.0f}%")


def fig3(res: Result, out: Path) -> Figure | str:
    sides = [s for s in res.field_sides()
             if s.fields.get("inertial_number") is not None or s.fields.get("shear_rate") is not None
             or ft.dvy_dy(s.fields) is not None]
    notes = _absent_notes(res)
    if not sides:
        return "Fig. 3 (inertial number, shear rate) not drawn: no side has the fields. "
    n = len(sides)
    fig = plt.figure(figsize=(3.4 * n + 6.0, 10.5))
    gs = fig.add_gridspec(2, n + 3, width_ratios=[1] * n + [0.07, 0.55, 1.6], hspace=0.3, wspace=0.3)
    gmax = finite_range(*[s.fields.get("shear_rate") for s in sides], hi_q=99.5)[1]
    gnorm = LogNorm(vmin=max(gmax * 1e-3, 1e-6), vmax=max(gmax, 1e-5))
    im_i = im_g = None
    for k, s in enumerate(sides):
        ff = s.fields
        ax = fig.add_subplot(gs[0, k])
        I = ff.get("inertial_number")
        if I is None:
            missing_text(ax, _side_note(s, "inertial_number"))
            notes.append(_side_note(s, "inertial_number"))
        else:
            im_i = _map(ax, ff, i_regimes(I), left=k == 0, cmap=I_CMAP, norm=I_NORM)
            _central_domain(ax, res)
            rows = _near_rows(ff, Y_NEAR)
            ax.set_title(f"(a) {s.label}: inertial number I\n{_i_fractions(I[rows, :])}", fontsize=8.5)
        ax = fig.add_subplot(gs[1, k])
        g = ff.get("shear_rate")
        if g is None:
            missing_text(ax, _side_note(s, "shear_rate"))
            notes.append(_side_note(s, "shear_rate"))
        else:
            im_g = _map(ax, ff, np.where(g > 0, g, np.nan), left=k == 0, cmap="magma", norm=gnorm)
            _central_domain(ax, res, label=False)
            ax.set_title(f"(b) {s.label}: shear rate " + r"$\dot\gamma$")
    if im_i is not None:
        cb = fig.colorbar(im_i, cax=fig.add_subplot(gs[0, n]), ticks=[0, 1, 2])
        cb.ax.set_yticklabels(I_LABELS, fontsize=7.5)
    if im_g is not None:
        fig.colorbar(im_g, cax=fig.add_subplot(gs[1, n]),
                     label=r"$\dot\gamma$ [$\sqrt{g/d}$] (log scale)")
    ax = fig.add_subplot(gs[:, n + 2])
    xr = ft.profile_positions(res.orifice)
    crit = res.critical
    top = 0.0
    for k, x in enumerate(xr):
        for s in sides:
            ff = s.fields
            g = ft.dvy_dy(ff)
            if g is None:
                continue
            rows = _near_rows(ff, Y_NEAR)
            v = np.abs(ft.column_at(ff, g, x))[rows]
            top = max(top, finite_range(v)[1])
            e = ft.column_err_at(ff, ff.err("dvy_dy"), x)
            errorbar(ax, ff.y[rows], v, None if e is None else e[rows], side=s.name, colour=COLOURS[k],
                     label=f"{s.label}, $x_R$ = {x:g}")
    ax.axhline(crit, color="k", lw=1.0, ls=":")
    ax.text(Y_NEAR, crit, f" critical {crit:g}", va="bottom", ha="right", fontsize=8)
    if abs(crit - 1e-3) > 1e-12:
        ax.axhline(1e-3, color="grey", lw=0.8, ls=":")
        ax.text(Y_NEAR, 1e-3, " 0.001", va="bottom", ha="right", fontsize=8, color="grey")
    ax.set_yscale("log")
    ax.set_ylim(min(crit, 1e-3) / 5, max(top, crit) * 2)
    ax.set_xlim(0, Y_NEAR)
    ax.set_xlabel("y / d")
    ax.set_ylabel(r"$|dv_y/dy|$ [$\sqrt{g/d}$]")
    ax.set_title(r"(c) $|dv_y/dy|(y)$ at $x_R$")
    ax.legend(ncol=1, fontsize=7)
    fig.suptitle(f"Paper Fig. 3: inertial number, shear rate and velocity gradient ({_case_tag(res)})",
                 y=0.93)
    footnote(fig, notes)
    return Figure(save(fig, out / "fig3_inertial_shear.png"),
                  "Fig. 3 - inertial number, shear rate, dv_y/dy",
                  "(a) I in the paper's three colours (red I > 0.1 collisional, blue 1e-3..0.1 dense, "
                  "green I < 1e-3 quasi-static, grey undefined); (b) shear rate, log colour scale; "
                  "(c) |dv_y/dy| against y at the three x_R, with the critical value that defines y_t."
                  + _cal_caption(res, "its own maps, dotted profiles"), notes)


# ---- Fig. 4: transition point ----------------------------------------------------------------------

def fig4(res: Result, out: Path) -> Figure | str:
    notes = _absent_notes(res)
    tables = []
    for s in res.field_sides():
        t, src = ft.transition_profile(s)
        if t is None:
            notes.append(f"{s.label}: no y_t ({src})")
        else:
            tables.append((s, t))
            if src.startswith("computed"):
                notes.append(f"{s.label}: y_t(x) {src}")
    if not tables:
        return "Fig. 4 (transition point) not drawn: no y_t(x) on either side. "
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for k, (s, t) in enumerate(tables):
        c = COLOURS[k]
        errorbar(ax, t["x"], t["y_t"], t.get("y_t_stderr"), side=s.name, colour=c, label=f"{s.label} $y_t(x)$")
        y0, e0 = s.number("y_t_axis")
        if math.isfinite(y0):
            ax.axhline(y0, color=c, lw=0.8, ls=":")
            if math.isfinite(e0):
                ax.axhspan(y0 - e0, y0 + e0, color=c, alpha=0.12, lw=0)
            ax.text(0.01, y0, f" {s.label} $y_t^0$ = {fmt(y0)}" + (f" ± {fmt(e0, 2)}" if math.isfinite(e0) else ""),
                    transform=ax.get_yaxis_transform(), va="bottom", fontsize=8, color=c)
    _central_domain(ax, res, label=False)
    if math.isfinite(res.orifice):
        ax.set_xlim(-0.55 * res.orifice, 0.55 * res.orifice)
    ax.set_ylim(0, 1.25 * max([finite_range(t["y_t"])[1] for _, t in tables] + [1.0]))
    ax.set_xlabel("x / d")
    ax.set_ylabel(r"$y_t$ / d")
    ax.legend(loc="lower center")
    ax.set_title(f"Paper Fig. 4: transition point $y_t(x)$ in the central domain\n"
                 f"critical $|dv_y/dy|$ = {res.critical:g} ({_case_tag(res)})")
    footnote(fig, notes)
    return Figure(save(fig, out / "fig4_transition_point.png"), "Fig. 4 - transition point y_t(x)",
                  "y_t(x) over the central domain |x| < D/2 (dashed lines); dotted: y_t0 on the axis "
                  "from summary.json with its standard error band." + _cal_caption(res), notes)


# ---- Fig. 5: sigma_yy at y_t and at the base --------------------------------------------------------

def fig5(res: Result, out: Path) -> Figure | str:
    notes = []
    fig, ax = plt.subplots(figsize=(8, 5))
    drawn = False
    W, D = res.width, res.orifice
    for s in res.sides.values():
        if not s.present:
            notes.append(f"{s.label}: missing ({'; '.join(s.notes) or 'not found'})")
            continue
        bp = ft.base_profile(s)
        if bp is None:
            notes.append(f"{s.label}: no base stress profile")
        else:
            errorbar(ax, bp["x"], bp["sigma_yy"], bp.get("sigma_yy_stderr"), side=s.name, colour=COLOURS[0],
                     label=f"{s.label}: base " + r"$\sigma^b_{yy}(x)$")
            drawn = True
        if s.fields is not None:
            t, src = ft.transition_profile(s)
            if t is not None and "sigma_yy_at_y_t" in t:
                errorbar(ax, t["x"], t["sigma_yy_at_y_t"], t.get("sigma_yy_at_y_t_stderr"), side=s.name,
                         colour=COLOURS[1], label=f"{s.label}: at $y_t(x)$", marker="s" if s.name == "dem" else "none")
                drawn = True
            y0, _ = s.number("y_t_axis")
            row = ft.row_at(s.fields, s.fields.get("sigma_yy"), y0)
            if row is not None:
                err = ft.row_err_at(s.fields, s.fields.err("sigma_yy"), y0)
                errorbar(ax, s.fields.x, row, err, side=s.name, colour=COLOURS[2],
                         label=f"{s.label}: along y = $y_t^0$ = {fmt(y0)}", marker="^" if s.name == "dem" else "none")
                drawn = True
        m, e = s.number("sigma_yy_base_mean")
        if math.isfinite(m) and math.isfinite(W) and math.isfinite(D):
            ls = SIDE_STYLE.get(s.name, SIDE_STYLE["dem"])["ls"]
            for sign in (-1, 1):
                xs = sorted([sign * (0.5 * D + 3), sign * (0.5 * W - 3)])
                ax.hlines(m, *xs, color=COLOURS[3], ls=ls, lw=2)
            ax.plot([], [], color=COLOURS[3], ls=ls, lw=2,
                    label=f"{s.label}: mean base {fmt(m)}" + (f" ± {fmt(e, 2)}" if math.isfinite(e) else ""))
    if not drawn:
        plt.close(fig)
        return "Fig. 5 (stress at y_t and at the base) not drawn: no stress data. "
    if math.isfinite(D):
        for x in (-0.5 * D, 0.5 * D):
            ax.axvline(x, color="k", ls="--", lw=0.8)
    ax.set_ylim(bottom=0)
    ax.set_xlabel("x / d")
    ax.set_ylabel(S_LABEL)
    ax.legend(fontsize=7, ncol=2, loc="upper center", bbox_to_anchor=(0.5, -0.13))
    ax.set_title(f"Paper Fig. 5: normal stress at the transition point and at the base ({_case_tag(res)})")
    footnote(fig, notes)
    return Figure(save(fig, out / "fig5_stress_transition_base.png"), "Fig. 5 - sigma_yy at y_t and at the base",
                  "sigma_yy^b(x) on the base, sigma_yy at y_t(x) over the central domain and along the "
                  "row y = y_t0 across the silo; thick lines: the mean base stress over its averaging "
                  "region (3 d clear of the orifice corners and side walls). DEM markers with standard "
                  "errors, continuum dashed." + _cal_caption(res), notes)


# ---- outlet profiles ---------------------------------------------------------------------------------

OUTLET_PANELS = (("phi", r"$\phi$", r"(a) packing fraction $\phi(x)$"),
                 ("v_y", r"$v_y$ [$\sqrt{g d}$]", "(b) vertical velocity $v_y(x)$"),
                 ("flux_density", r"$\phi v_y$ [$\rho \sqrt{g d}$]", r"(c) mass flux density $\phi v_y(x)$"))


def outlet_profile(side: Side) -> tuple[dict | None, str]:
    """The side's /profiles/outlet table as siloflow wrote it (compare/fields/outlet_profile.hpp),
    or None and why not: the profile is read, never recomputed here."""
    ff = side.fields
    if ff is None:
        return None, f"{side.label}: no fields file"
    t = ff.profiles.get("outlet")
    if t is None or "x" not in t:
        return None, (f"{side.label}: {side.name}/fields.h5 has no /profiles/outlet table (written by an older "
                      "siloflow: rerun that side)")
    return t, ""


def fig_outlet(res: Result, out: Path) -> Figure | str:
    notes = _absent_notes(res)
    tables = []
    for s in res.field_sides():
        t, why = outlet_profile(s)
        if t is None:
            notes.append(why)
        else:
            tables.append((s, t))
    if not tables:
        return "Outlet profiles not drawn: neither side's fields.h5 has /profiles/outlet. "
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.4))
    y_row = None
    for k, (s, t) in enumerate(tables):
        out_obj = (s.summary or {}).get("outlet") or {}
        y_row = out_obj.get("y", y_row)
        for ax, (col, _, _) in zip(axes, OUTLET_PANELS):
            if col in t:
                errorbar(ax, t["x"], t[col], t.get(col + "_stderr"), side=s.name, colour=COLOURS[k], label=s.label)
    for ax, (_, ylabel, title) in zip(axes, OUTLET_PANELS):
        _central_domain(ax, res, label=False)
        ax.set_xlabel("x / d")
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        if math.isfinite(res.orifice):
            ax.set_xlim(-0.55 * res.orifice, 0.55 * res.orifice)
    axes[0].legend(fontsize=8)
    where = f"outlet row y = {fmt(y_row)} d" if isinstance(y_row, (int, float)) else "outlet row"
    fig.suptitle(f"Outlet profiles across the orifice, {where} ({_case_tag(res)})")
    footnote(fig, notes)
    return Figure(save(fig, out / "outlet_profiles.png"), "Outlet profiles",
                  "phi, v_y and the mass flux density phi v_y in the outlet row (the lowest cell row "
                  "entirely above y = 0) over the columns |x| < D/2 (dashed lines), from /profiles/outlet of "
                  "each fields.h5 (compare/fields/outlet_profile.cpp). DEM markers with standard errors, "
                  "continuum dashed; an incompressible continuum model has the uniform phi = rho_b / rho. The "
                  "table 'Outlet flux decomposition' gives the orifice integrals." + _cal_caption(res), notes)


# ---- continuum minus DEM -----------------------------------------------------------------------------

def _diff_sides(res: Result) -> list[Side]:
    """The continuum sides to difference against the DEM: the continuum, and the calibrated one
    where this result has its fields (one more row of maps)."""
    cal = res.sides.get(CALIBRATED)
    return [res.continuum] + ([cal] if cal is not None and cal.fields is not None else [])


def _diff_row(fig, gs, row: int, res: Result, side: Side, notes: list[str]) -> None:
    """One row of difference maps, side minus DEM, for v_y and pressure."""
    dem, con = res.dem.fields, side.fields
    names = [("vy", r"$v_y$", r"[$\sqrt{g d}$]"), ("pressure", "P", r"[$\rho g d$]")]
    who = SIDE_SHORT.get(side.name, side.name)
    tag = "" if side.name == "continuum" else f"{who}: "
    for k, (name, sym, unit) in enumerate(names):
        ax = fig.add_subplot(gs[row, 3 * k])
        cax = fig.add_subplot(gs[row, 3 * k + 1])
        a, b = dem.get(name), con.get(name)
        if a is None or b is None:
            missing_text(ax, f"'{name}' missing on the " + ("DEM" if a is None else who) + " side")
            cax.set_axis_off()
            notes.append(f"{tag}{name}: missing on one side")
            continue
        if not con.same_grid(dem):
            b = ft.resample(con, b, dem)
        d = b - a
        if not np.isfinite(d).any():
            missing_text(ax, f"{name}: no cell where both sides are defined")
            cax.set_axis_off()
            notes.append(f"{tag}{name}: the difference is undefined everywhere (NaN on one side)")
            continue
        lim = finite_range(np.abs(d), hi_q=99.0)[1]
        im = _map(ax, dem, d, ymax=math.inf, left=k == 0, cmap="RdBu_r", vmin=-lim, vmax=lim)
        _central_domain(ax, res, label=False)
        fin = d[np.isfinite(d)]
        rms = float(np.sqrt(np.mean(fin ** 2))) if fin.size else math.nan
        peak = np.max(np.abs(fin)) if fin.size else math.nan
        ax.set_title(f"{sym}: {who} - DEM\nRMS {fmt(rms)}, max |.| {fmt(peak)}")
        fig.colorbar(im, cax=cax, label=f"$\\Delta$ {sym} {unit}")


def fig_diff(res: Result, out: Path) -> Figure | str:
    dem, con = res.dem.fields, res.continuum.fields
    if dem is None or con is None:
        return ("Difference maps (continuum minus DEM) not drawn: they need both sides' fields. "
               )
    notes = []
    sides = _diff_sides(res)
    for s in sides:
        if not s.fields.same_grid(dem):
            notes.append(f"{SIDE_SHORT.get(s.name, s.name)} fields interpolated (bilinear) onto the DEM grid")
    aspect = dem.ny * dem.dy / max(dem.nx * dem.dx, 1e-9)
    panel_w = min(3.4, 9.0 / aspect)
    n = len(sides)
    fig = plt.figure(figsize=(2 * panel_w + 2.6, n * panel_w * aspect + 1.0))
    gs = fig.add_gridspec(n, 5, width_ratios=[1, 0.06, 0.45, 1, 0.06], wspace=0.08)
    for row, s in enumerate(sides):
        _diff_row(fig, gs, row, res, s, notes)
    fig.suptitle(f"Continuum minus DEM ({_case_tag(res)})")
    footnote(fig, notes)
    cal = (" Second row: the continuum with the DEM-calibrated mu(I) minus DEM, on the same grid."
           if n > 1 else "")
    return Figure(save(fig, out / "diff_vy_pressure.png"), "Difference maps - continuum minus DEM",
                  "v_y and pressure, continuum minus DEM on the DEM's coarse-graining grid (red: "
                  "continuum larger). v_y is negative downwards, so blue near the orifice means a "
                  "faster continuum outflow." + cal, notes)


FILES = ("fig2_velocity.png", "fig3_inertial_shear.png", "fig4_transition_point.png",
           "fig5_stress_transition_base.png", "outlet_profiles.png", "diff_vy_pressure.png")
FIGURES = (fig2, fig3, fig4, fig5, fig_outlet, fig_diff)


def make_figures(res: Result, out: Path) -> tuple[list[Figure], list[str]]:
    """All figures of one result; returns those written and notes on those not drawn."""
    return draw_all(FIGURES, (res,), out, FILES)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("dir", type=Path, help="result directory (holding case.toml, dem/, continuum/)")
    p.add_argument("--out", type=Path, default=None, help="figure directory (default DIR/figures)")
    a = p.parse_args(argv)
    try:
        res = load_result(a.dir)
    except NotAResultDir as e:
        print(f"figures.py: {e}", file=sys.stderr)
        return 2
    written, skipped = make_figures(res, a.out or a.dir / "figures")
    for f in written:
        print(f"wrote {f.path}")
    for s in skipped:
        print(f"note: {s}")
    for n in res.notes + [n for s in res.sides.values() for n in s.notes]:
        print(f"note: {n}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
