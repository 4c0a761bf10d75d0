#!/usr/bin/python3
"""Self-contained HTML report of a siloflow result or sweep directory.

    report.py DIR_OR_SWEEPDIR

For a result directory (case.toml, dem/, continuum/, compare/) it draws the figures of figures.py
into DIR/figures and writes DIR/report.html: the case as run, the table of compared numbers from
compare/summary.json, the figures, and a note for everything missing. For a sweep directory
(sweep.json) it draws the figures of sweep_figures.py, and those of figures.py for one
representative point, and writes SWEEPDIR/report.html with the points, the fits and the sweep's
compared numbers; a sweep run with --calibrated (continuum_calibrated/ in its points) also gets the
DEM-against-calibrated-continuum numbers, the calibration (SWEEPDIR/calibration/calibration.json)
and the calibrated side in its tables and figures. Where compare/summary.json has a "verdict", both
kinds show it ranked with its figures (verdict_figures.py: m_f against D and H, every run's model
mu(I) and Phi(I) over the DEM's cells, the fluidity fields side by side). The PNGs are embedded
(base64), the CSS is inline: the file stands alone.
Exit code 2 when the path is neither kind of directory.
"""

from __future__ import annotations

import argparse
import base64
import datetime as _dt
import html
import json
import math
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import calibration_figure as calibration_figure_module  # noqa: E402
import figures as single_figures  # noqa: E402
import group_figures  # noqa: E402
import verdict_figures  # noqa: E402
import sweep_figures  # noqa: E402
from plotkit import Figure  # noqa: E402
from siloflow_io import (ALL_SIDES, CALIBRATED, COMPARED, SIDE_LABEL, SIDES, NotAResultDir, Result,  # noqa: E402
                         Sweep, compared_rows, is_result_dir, is_sweep_dir, load_calibration, load_result,
                         load_sweep, num,
                         value_err, write_atomically)

UNITS = {
    "mass_flow_rate": "rho g^1/2 d^3/2", "y_t_axis": "d", "sigma_yy_base_mean": "rho g d",
    "sigma_yy_at_y_t_axis": "rho g d", "phi_bulk": "1", "C_prime": "1", "k": "d", "K_base": "1",
    "K_transition": "1",
}
MEANING = {
    "mass_flow_rate": "mass flow rate m_f",
    "y_t_axis": "transition point on the axis y_t0",
    "sigma_yy_base_mean": "mean base normal stress (3 d clear of corners and walls)",
    "sigma_yy_at_y_t_axis": "normal stress sigma_yy at (0, y_t0)",
    "phi_bulk": "bulk packing fraction",
    "C_prime": "Beverloo C'", "k": "Beverloo k", "K_base": "Janssen K at the base",
    "K_transition": "Janssen K at the transition point",
}

CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;margin:0 auto;max-width:1200px;
padding:1em 2em;color:#222;line-height:1.4}
h1{font-size:1.6em;border-bottom:2px solid #345;padding-bottom:.2em}h2{font-size:1.25em;margin-top:1.6em;
color:#234}table{border-collapse:collapse;margin:.6em 0;font-size:.92em}th,td{border:1px solid #bbb;
padding:.25em .6em;text-align:right}th{background:#e8eef4}td.l,th.l{text-align:left}tr:nth-child(even){background:#f7f9fb}
.yes{color:#0a6b2a;font-weight:600}.no{color:#b00020;font-weight:600}.na{color:#777}
.notes{background:#fff4f4;border:1px solid #d99;padding:.5em 1em;border-radius:4px}
.ok{background:#f2faf3;border:1px solid #9c9;padding:.5em 1em;border-radius:4px}
pre{background:#f5f5f5;border:1px solid #ddd;padding:.6em;overflow-x:auto;font-size:.85em}
figure{margin:1.2em 0;border-top:1px solid #ddd;padding-top:.6em}figure img{max-width:100%;height:auto}
figcaption{font-size:.9em;color:#333;margin-top:.3em}.small{font-size:.85em;color:#555}
details{margin:.4em 0}summary{cursor:pointer}
"""


# ---- formatting ----------------------------------------------------------------------------------

def esc(text) -> str:
    return html.escape(str(text), quote=True)


def fmt_num(v: float, sig: int = 4) -> str:
    if v is None or not math.isfinite(v):
        return "n/a"
    return f"{v:.{sig}g}"


def fmt_pm(v: float, e: float) -> str:
    """value ± error, the value rounded to the error's second significant digit."""
    if v is None or not math.isfinite(v):
        return "n/a"
    if e is None or not math.isfinite(e) or e <= 0:
        return fmt_num(v)
    decimals = max(0, 1 - int(math.floor(math.log10(e))))
    return f"{v:.{decimals}f} ± {e:.{decimals}f}"


def agree_cell(a) -> str:
    if a is True:
        return '<td class="yes">yes</td>'
    if a is False:
        return '<td class="no">no</td>'
    return '<td class="na">n/a</td>'


def table(headers: list[str], rows: list[list[str]], left: int = 1) -> str:
    """rows hold ready HTML cells (strings starting with <td) or plain text."""
    out = ["<table><tr>" + "".join(f'<th class="l">{esc(h)}</th>' if k < left else f"<th>{esc(h)}</th>"
                                   for k, h in enumerate(headers)) + "</tr>"]
    for r in rows:
        cells = []
        for k, c in enumerate(r):
            if isinstance(c, str) and c.startswith("<td"):
                cells.append(c)
            else:
                cells.append(f'<td class="l">{esc(c)}</td>' if k < left else f"<td>{esc(c)}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    return "\n".join(out) + "</table>"


def notes_box(notes: list[str]) -> str:
    notes = [n for n in dict.fromkeys(notes) if n]
    if not notes:
        return '<div class="ok">Nothing is missing: both sides, the comparison and every figure are present.</div>'
    items = "".join(f"<li>{esc(n)}</li>" for n in notes)
    return f'<div class="notes"><b>Missing or incomplete</b><ul>{items}</ul></div>'


def embed(fig: Figure) -> str:
    data = base64.b64encode(Path(fig.path).read_bytes()).decode("ascii")
    extra = "".join(f"<br><span class='no'>{esc(n)}</span>" for n in fig.notes)
    return (f'<figure id="{esc(Path(fig.path).stem)}"><h3>{esc(fig.title)}</h3>'
            f'<img alt="{esc(fig.title)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{esc(fig.caption)} <span class='small'>({esc(Path(fig.path).name)})</span>{extra}"
            "</figcaption></figure>")


def page(title: str, body: list[str]) -> str:
    stamp = _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>{esc(title)}</title>"
            f"<style>{CSS}</style></head><body>\n<h1>{esc(title)}</h1>\n"
            f"<p class=\"small\">Generated {esc(stamp)} by compare/report/report.py. Units: lengths in the "
            "mean grain diameter d, velocities in sqrt(g d), stresses in rho g d, mass flow rates in "
            "rho g^1/2 d^3/2 (rho the grains' areal density). DEM: discrete element reference; continuum: "
            "the continuum solver on the same silo, with the rheology model named below.</p>\n" + "\n".join(body) + "\n</body></html>\n")


# ---- compared numbers ----------------------------------------------------------------------------

def _rows_table(rows: list[dict], cont: str, ratio: str, extra: dict | None = None) -> str:
    """The compared-numbers table of compared_rows(); `cont` and `ratio` head the continuum's
    columns, `extra` (header, {quantity name: cell}) adds a last column."""
    body = []
    for r in rows:
        base = r["name"].split(" / ")[-1]
        body.append([r["name"], MEANING.get(base, ""), UNITS.get(base, ""), fmt_pm(r["dem"], r["dem_err"]),
                     fmt_pm(r["continuum"], r["continuum_err"]), fmt_num(r["ratio"], 3), agree_cell(r["agree"])]
                    + ([extra["cells"].get(r["name"], "n/a")] if extra else []))
    return table(["quantity", "meaning", "unit", "DEM ± err", cont, ratio, "agree"]
                 + ([extra["header"]] if extra else []), body, left=3)


def compare_table(compare: dict | None, sides: dict | None, notes: list[str], where: str) -> str:
    rows = compared_rows(compare)
    if rows:
        return _rows_table(rows, "continuum ± err", "ratio cont/DEM")
    if isinstance(compare, dict):
        notes.append(f"{where}/compare/summary.json holds no compared quantities")
    if not sides:
        return "<p class='no'>No compared numbers: compare/summary.json is missing.</p>"
    body = []
    cal = sides.get(CALIBRATED)  # a result with the calibrated continuum: two more columns
    for q in COMPARED + ("phi_bulk",):
        dv, de = sides["dem"].number(q)
        cv, ce = sides["continuum"].number(q)
        row = [q, MEANING.get(q, ""), UNITS.get(q, ""), fmt_pm(dv, de), fmt_pm(cv, ce), fmt_num(_ratio(cv, dv), 3)]
        if cal is not None:
            kv, ke = cal.number(q)
            row += [fmt_pm(kv, ke), fmt_num(_ratio(kv, dv), 3)]
        body.append(row + [agree_cell(None)])
    heads = ["quantity", "meaning", "unit", "DEM ± err", "continuum ± err", "ratio cont/DEM"]
    if cal is not None:
        heads += ["calibrated cont. ± err", "ratio cal./DEM"]
    return (f"<p class='no'>compare/summary.json is missing: the numbers below come from the "
            f"{'two' if cal is None else 'three'} summary.json files; no agreement test was made.</p>"
            + table(heads + ["agree"], body, left=3))


def _ratio(v: float, ref: float) -> float:
    return v / ref if math.isfinite(ref) and math.isfinite(v) and ref != 0 else math.nan


def calibrated_table(compare: dict | None) -> str | None:
    """DEM against the continuum with the DEM-calibrated mu(I): compare/summary.json's "calibrated"
    comparison, with the literature continuum's ratio beside it (did the calibration help?). None
    when there is no such comparison, so a report without it has no such section."""
    cal = compare.get("calibrated") if isinstance(compare, dict) else None
    if not isinstance(cal, dict):
        return None
    rows = compared_rows(cal)
    if not rows:
        return "<p class='no'>compare/summary.json's \"calibrated\" holds no compared quantities.</p>"
    literature = {r["name"]: fmt_num(r["ratio"], 3) for r in compared_rows(compare)}
    crit = cal.get("agreement_criterion")
    return (_rows_table(rows, "calibrated cont. ± err", "ratio cal./DEM",
                        {"header": "ratio cont./DEM (literature mu(I))", "cells": literature})
            + (f"<p class='small'>agree: {esc(crit)}</p>" if isinstance(crit, str) else ""))


def side_details(res: Result) -> str:
    keys = [("runs", "runs"), ("n_particles", "grains"), ("phi0", "phi0"), ("phi_bulk", "phi_bulk"),
            ("converged", "converged"), ("steps", "steps"), ("wall_seconds", "wall time [s]")]
    rows = []
    names = list(res.sides)  # DEM, continuum, and the calibrated continuum where there is one
    for key, label in keys:
        vals = []
        for side in names:
            s = res.sides[side].summary or {}
            v = s.get(key)
            if isinstance(v, (bool, int, str)) or v is None:
                vals.append("n/a" if v is None else str(v))
            else:
                vals.append(fmt_pm(*value_err(s, key)))
        if any(v != "n/a" for v in vals):
            rows.append([label] + vals)
    # A steady solve accepted in a limit cycle (continuum summary "stall"): its band of Q, the
    # iteration error already inside the continuum's error of m_f.
    sums = [res.sides[side].summary or {} for side in names]
    if any(isinstance(sm.get("stall"), dict) for sm in sums):
        rows.append(["accepted in a limit cycle: band of Q"] +
                    [fmt_num(sm["stall"].get("q_band_relative"), 2) if isinstance(sm.get("stall"), dict)
                     else ("no" if "stall" in sm else "n/a") for sm in sums])
    for side in names:
        w = (res.sides[side].summary or {}).get("warnings")
        if isinstance(w, list) and w:
            rows.append([f"{side} warnings", "; ".join(map(str, w[:5])) + (" ..." if len(w) > 5 else "")]
                        + [""] * (len(names) - 1))
    rh = _rheology_row(res)
    if rh:
        rows.append(rh)
    return (table([""] + [SIDE_LABEL[n] for n in names], rows) if rows
            else "<p class='na'>no run details in the summaries</p>")


def continuum_rheology(res: Result, name: str = "continuum") -> dict | None:
    """The rheology a continuum side ran with: its summary's "rheology" (the model's name and all
    its parameters, continuum/rheology_*.cpp); for an older summary without one, the comparison's
    note of the case's mu(I)."""
    rh = (res.sides[name].summary or {}).get("rheology") if name in res.sides else None
    if name == "continuum" and not isinstance(rh, dict):
        rh = (res.compare or {}).get("rheology")
    return rh if isinstance(rh, dict) else None


def _rheology_row(res: Result) -> list[str] | None:
    """The rheology model and parameters each continuum side ran with (rheology_text)."""
    names = list(res.sides)
    if not any(n != "dem" and res.sides[n].present for n in names):
        return None
    cells = ["" if n == "dem" else rheology_text(continuum_rheology(res, n)) for n in names]
    return ["rheology (model, parameters)"] + cells


def _param_text(v) -> str:
    if isinstance(v, bool) or isinstance(v, str):
        return str(v)
    if isinstance(v, (int, float)):
        return fmt_num(v)
    return json.dumps(v) if v is not None else "n/a"


def rheology_text(rh) -> str:
    """Every key of a summary's "rheology" object: model first, then the parameters as written
    (KEY_stderr folded into KEY ± error); nested objects (a calibration's record) left out."""
    if not isinstance(rh, dict):
        return "n/a"
    keys = [k for k in rh if not k.endswith("_stderr") and not isinstance(rh[k], (dict, list))]
    keys.sort(key=lambda k: k != "model")
    parts = []
    for k in keys:
        v = rh[k]
        if isinstance(v, (int, float)) and not isinstance(v, bool) and f"{k}_stderr" in rh:
            parts.append(f"{k} = {fmt_pm(*value_err(rh, k))}")
        else:
            parts.append(f"{k} = {_param_text(v)}")
    return ", ".join(parts)


OUTLET_ROWS = (("flux", "flux Q = sum phi v_y dx through the outlet row", "rho g^1/2 d^3/2"),
               ("phi_flux_weighted", "flux-weighted packing fraction Q / V", "1"),
               ("v_y_mean", "mean v_y over the orifice V / (n dx)", "sqrt(g d)"),
               ("velocity_integral", "velocity integral V = sum v_y dx", "d sqrt(g d)"))


def outlet_table(compare: dict | None, notes: list[str], where: str) -> str:
    """compare/summary.json's "outlet": the orifice integrals of both sides and the decomposition
    of the continuum/DEM flux ratio into a density and a velocity factor, as the C++ wrote them
    (compare/fields/outlet_profile.hpp); nothing is recomputed here."""
    o = compare.get("outlet") if isinstance(compare, dict) else None
    if not isinstance(o, dict):
        if isinstance(compare, dict):
            notes.append(f"{where}/compare/summary.json has no \"outlet\" (written by an older siloflow)")
        return "<p class='no'>No outlet integrals: compare/summary.json has no \"outlet\".</p>"
    rows = []
    for key, meaning, unit in OUTLET_ROWS:
        q = o.get(key) or {}
        dv, de = value_err(q, "dem")
        cv, ce = value_err(q, "continuum")
        rows.append([key, meaning, unit, fmt_pm(dv, de), fmt_pm(cv, ce), fmt_num(num(q.get("ratio")), 4)])
    dec = o.get("decomposition") or {}
    fr, dn, vl = (value_err(dec, k) for k in ("flux_ratio", "density_factor", "velocity_factor"))
    split = table(["flux ratio Q_c / Q_d", "", "density factor", "", "velocity factor"],
                  [[fmt_pm(*fr), "=", fmt_pm(*dn), "x", fmt_pm(*vl)]], left=0)
    defn = o.get("definition")
    return (table(["integral", "meaning", "unit", "DEM ± err", "continuum", "ratio cont/DEM"], rows, left=3)
            + split
            + "<p class='small'>density factor = flux-weighted phi ratio, velocity factor = velocity-integral "
              "ratio; errors first order from the DEM's jackknife errors alone (the continuum is "
              "deterministic). Profiles: figure 'Outlet profiles'.</p>"
            + (f"<p class='small'>Definition: {esc(defn)}</p>" if isinstance(defn, str) else ""))


def presence(res: Result) -> str:
    cells = []
    for s in res.sides:
        side = res.sides[s]
        ok = side.present
        what = ("summary" if side.summary is not None else "") + (" + fields" if side.fields is not None else "")
        cells.append(f"<span class='{'yes' if ok else 'no'}'>{esc(side.label)}: "
                     f"{esc(what.strip(' +') if ok else 'MISSING')}</span>")
    cmp_ok = res.compare is not None
    cells.append(f"<span class='{'yes' if cmp_ok else 'no'}'>comparison: {'present' if cmp_ok else 'MISSING'}</span>")
    return "<p>" + " &nbsp;|&nbsp; ".join(cells) + "</p>"


# ---- the two kinds of report ---------------------------------------------------------------------

def result_body(res: Result, figdir: Path, notes: list[str], heading_level: int = 2) -> list[str]:
    h = f"h{heading_level}"
    figs, skipped = single_figures.make_figures(res, figdir)
    notes.extend(res.notes)
    for s in res.sides.values():
        notes.extend(s.notes)
    notes.extend(skipped)
    case = (f"<pre>{esc(res.case_text)}</pre>" if res.case_text is not None
            else "<p class='no'>case.toml is missing from the result directory.</p>")
    cal = calibrated_table(res.compare)
    return [f"<{h}>Compared numbers</{h}>", compare_table(res.compare, res.sides, notes, str(res.dir)),
            f"<{h}>Outlet flux decomposition</{h}>", outlet_table(res.compare, notes, str(res.dir))] + \
           ([f"<{h}>Compared numbers: DEM against the continuum with the DEM-calibrated mu(I)</{h}>", cal]
            if cal is not None else []) + \
           result_calibration_section(res, figdir, notes, h) + \
           verdict_section(res.compare, figdir, notes, h, res.dir, {res.dir.name: res}) + \
           [f"<{h}>Runs</{h}>", side_details(res),
            f"<{h}>Case as run</{h}>", f"<p class='small'>{esc(res.dir / 'case.toml')}</p>", case,
            f"<{h}>Figures</{h}>"] + [embed(f) for f in figs] + \
           [f"<p class='no'>{esc(s)}</p>" for s in skipped]


# ---- the verdict: every continuum run against the DEM, ranked ------------------------------------

VERDICT_QUANTITIES = (("mass_flow_rate", "m_f"), ("y_t_axis", "y_t0"), ("sigma_yy_at_y_t_axis", "sigma_yy(y_t0)"),
                      ("sigma_yy_base_mean", "sigma_yy base"))
VERDICT_FITS = (("C_prime", "C'"), ("k", "k"), ("K_base", "K_base"), ("K_transition", "K_t"))


def _goal_cell(v) -> str:
    return agree_cell(v if isinstance(v, bool) else None)


def _q_cells(q: dict | None) -> list[str]:
    dv, de = value_err(q, "dem")
    cv, _ = value_err(q, "continuum")
    ce = ((q or {}).get("continuum") or {}).get("discretisation_error")
    return [fmt_pm(dv, de), fmt_pm(cv, ce if isinstance(ce, (int, float)) else float("nan")),
            fmt_num(num((q or {}).get("ratio"))), agree_cell((q or {}).get("agree"))]


def verdict_section(compare: dict | None, figdir: Path, notes: list[str], h: str = "h2",
                    base: Path | None = None, results: dict | None = None) -> list[str]:
    """The verdict siloflow wrote into compare/summary.json: the ranking, the fits and every point
    of every run, and its figures (nothing is computed here). `base` is the result or sweep
    directory (its calibration/ holds the DEM cells), `results` maps the verdict's point names to
    their loaded results (for the fluidity fields)."""
    v = compare.get("verdict") if isinstance(compare, dict) else None
    if not isinstance(v, dict) or not v.get("runs"):
        return []
    runs = {r.get("label"): r for r in v["runs"]}
    out = [f"<{h}>Verdict: which model reproduces the DEM</{h}>",
           f"<p class='small'>{esc(v.get('criterion', ''))}. {esc(v.get('chi2_definition', ''))}. "
           f"Goal: {esc(v.get('goal_definition', ''))}.</p>"]
    rows = []
    for k, label in enumerate(v.get("ranking", []), 1):
        r = runs.get(label, {})
        goal = r.get("goal", {})
        rows.append([str(k), label, rheology_text(r.get("parameters")), fmt_num(num(r.get("chi2_per_term"))),
                     str(r.get("chi2_terms", "")), fmt_num(num(r.get("chi2_mass_flow_rate"))),
                     f"{r.get('agreeing', 0)} / {r.get('compared', 0)}",
                     _goal_cell(goal.get("m_f_within_3_percent")), _goal_cell(goal.get("y_t0_within_2_d")),
                     _goal_cell(goal.get("K_within_15_percent"))])
    out.append(table(["rank", "run", "parameters", "chi2 / term", "terms", "chi2 of m_f", "agreeing",
                      "m_f within 3 %", "y_t0 within 2 d", "K within 15 %"], rows, left=3))
    frows = []
    for label in v.get("ranking", []):
        r = runs.get(label, {})
        for key, name in VERDICT_FITS:
            q = (r.get("fits") or {}).get(key)
            if isinstance(q, dict):
                frows.append([label, name] + _q_cells(q))
    if frows:
        out += ["<p>Fitted C' and k (Beverloo) and K (Janssen) of each run beside the DEM's:</p>",
                table(["run", "quantity", "DEM", "continuum", "ratio", "agree"], frows, left=2)]
    prows = []
    for label in v.get("ranking", []):
        for p in runs.get(label, {}).get("points", []):
            for key, name in VERDICT_QUANTITIES:
                prows.append([label, p.get("point", ""), name] + _q_cells(p.get(key)))
    out += ["<details><summary>Every point of every run</summary>",
            table(["run", "point", "quantity", "DEM", "continuum (± discretisation error)", "ratio", "agree"],
                  prows, left=3), "</details>"]
    crows = []
    for c in v.get("calibration_consistency", []):
        params = c.get("parameters") or []
        if not params:
            crows.append([c.get("model", ""), c.get("status", ""), "-", "-", "-", "-", c.get("reason", "")])
        for q in params:
            crows.append([c.get("model", ""), c.get("status", ""), q.get("key", ""),
                          fmt_pm(num(q.get("cells")), num(q.get("cells_stderr"))),
                          fmt_pm(num(q.get("discharge")), num(q.get("discharge_stderr"))),
                          fmt_num(num(q.get("z"))), c.get("reason", "")])
    if crows:
        criterion = next((c.get("criterion", "") for c in v["calibration_consistency"]), "")
        out += [f"<p>Cell calibration against discharge calibration of each model ({esc(criterion)}):</p>",
                table(["model", "status", "parameter", "cells", "discharge", "z", "note"], crows, left=3)]
    figs, skipped = verdict_figures.verdict_figure(v, figdir)
    # A single point has no m_f(D) or m_f(H) to draw: nothing is missing then.
    if max((len(r.get("points", [])) for r in v["runs"]), default=0) > 1:
        notes.extend(skipped)
    if base is not None:
        more, skipped = verdict_figures.curves_figure(v, base, figdir)
        figs += more
        notes.extend(skipped)
    if results:
        more, skipped = verdict_figures.fluidity_figure(v, results, figdir)
        figs += more
        notes.extend(skipped)
    out += [embed(f) for f in figs]  # each figure's notes under it
    return out


# ---- provenance: which code made each result, and this report --------------------------------------

PROVENANCE_KEYS = ("siloflow_version", "git_commit", "git_dirty", "build_type", "created_utc", "host")


def report_provenance() -> dict | None:
    """The provenance siloflow passes to the report (SILOFLOW_PROVENANCE, JSON), or None when
    report.py runs on its own."""
    try:
        value = json.loads(os.environ.get("SILOFLOW_PROVENANCE", ""))
    except ValueError:
        return None
    return value if isinstance(value, dict) else None


def provenance_of(obj) -> dict | None:
    """A summary's "provenance" (None for files written before siloflow recorded it)."""
    return obj.get("provenance") if isinstance(obj, dict) else None


def provenance_section(entries: list[tuple[str, dict | None]], h: str = "h2") -> list[str]:
    """A table with one row per (file, provenance): siloflow version, git commit, dirty, build
    type, when and where it was written; "n/a" where not recorded."""
    rows = []
    for what, prov in entries:
        prov = prov if isinstance(prov, dict) else {}
        rows.append([what] + [str(prov.get(k, "n/a")) for k in PROVENANCE_KEYS])
    return [f"<{h}>Provenance</{h}>",
            "<p class='small'>The code that wrote each file (<code>siloflow --version</code>): a result can be "
            "traced to its commit; git dirty = true means uncommitted changes at build time.</p>",
            table(["file", "version", "git commit", "git dirty", "build type", "written (UTC)", "host"], rows)]


def result_provenance(res: Result, prefix: str = "") -> list[tuple[str, dict | None]]:
    out = [(f"{prefix}{side}/summary.json", provenance_of(res.sides[side].summary)) for side in res.sides]
    if isinstance(res.compare, dict):
        out.append((f"{prefix}compare/summary.json", provenance_of(res.compare)))
    return out


def single_report(path: Path) -> Path:
    res = load_result(path)
    notes: list[str] = []
    body = result_body(res, path / "figures", notes)
    title = f"siloflow report: {res.case.get('case', {}).get('name') or path.name}"
    desc = res.case.get("case", {}).get("description")
    head = [f"<p>Result directory <code>{esc(path.resolve())}</code>"
            + (f" &mdash; {esc(desc)}" if desc else "") + "</p>",
            f"<p>Silo: width W = {fmt_num(res.width)} d, orifice D = {fmt_num(res.orifice)} d, fill height "
            f"H = {fmt_num(res.fill_height)} d; transition point at |dv_y/dy| = {fmt_num(res.critical)} sqrt(g/d).</p>",
            f"<p>Continuum rheology: {esc(rheology_text(continuum_rheology(res)))}.</p>",
            "<h2>Status</h2>", presence(res), notes_box(notes)]
    body += provenance_section([("this report", report_provenance())] + result_provenance(res))
    out = path / "report.html"
    write_atomically(out, page(title, head + body).encode("utf-8"))
    return out


SIDE_COLUMN = {"dem": "DEM", "continuum": "cont.", CALIBRATED: "cal."}


def points_table(sw: Sweep) -> str:
    sides = sw.sides  # the calibrated continuum's columns only in a sweep that has it
    keys = sw.varied_keys
    rows = []
    for p in sorted(sw.points, key=lambda p: ([str(p.varied.get(k)) for k in keys], p.orifice, p.fill_height)):
        cells = [esc(group_figures.value_text(p.varied.get(k, "n/a"))) for k in keys]
        cells += [fmt_num(p.orifice), fmt_num(p.fill_height)]
        try:
            rel = p.dir.relative_to(sw.dir)
        except ValueError:
            rel = p.dir
        cells.append(str(rel))
        if p.result is None:
            rows.append(cells + [f"<td class='no' colspan='{4 * len(sides)}'>" + esc(p.note or "missing") + "</td>"])
            continue
        for q in ("mass_flow_rate", "y_t_axis", "sigma_yy_base_mean", "sigma_yy_at_y_t_axis"):
            for side in sides:
                s = p.result.side(side)
                cells.append(fmt_pm(*s.number(q)) if s.present else "<td class='no'>missing</td>")
        rows.append(cells)
    heads = keys + ["D", "H", "dir"] + [f"{q} {SIDE_COLUMN[s]}" for q in ("m_f", "y_t0", "sigma_b mean", "sigma_t0")
                                        for s in sides]
    return table(heads, rows, left=3 + len(keys))


def fit_sides(fits: dict) -> list[str]:
    """DEM, continuum, and the calibrated continuum where any fit kind has entries for it."""
    have = {side for kind in sweep_figures.FIT_MARKERS for side in ALL_SIDES
            if sweep_figures.fit_side(fits, kind, side)}
    return [s for s in ALL_SIDES if s in SIDES or s in have]


def fits_tables(fits: dict | None, where: Path) -> str:
    if not isinstance(fits, dict):
        return f"<p class='no'>{esc(where / 'compare' / 'fits.json')} is missing: no fits.</p>"
    out = []
    rows = []
    sides = fit_sides(fits)
    for side in sides:
        for e in sweep_figures.fit_side(fits, "beverloo", side):
            rows.append([side, fmt_num(sweep_figures._key_num(e, "fill_height", "H")),
                         fmt_pm(*value_err(e, "C_prime", "C", "Cprime")), fmt_pm(*value_err(e, "k")),
                         fmt_num(num(e.get("phi0")))])
    out.append("<h3>Beverloo, m_f = C' phi0 (D - k)^3/2</h3>"
               + (table(["side", "H", "C'", "k [d]", "phi0"], rows) if rows else "<p class='no'>no Beverloo fits</p>"))
    rows = []
    for side in sides:
        for e in sweep_figures.fit_side(fits, "janssen", side):
            rows.append([side, fmt_num(num(e.get("orifice", e.get("key")))),
                         fmt_pm(*value_err(e.get("base", {}), "K")), fmt_pm(*value_err(e.get("transition", {}), "K")),
                         fmt_num(num(e.get("gamma"))), fmt_num(num(e.get("y_t0")))])
    out.append("<h3>Janssen, sigma_yy = gamma W / (2 mu_w K) (1 - exp(-2 mu_w K z / W))</h3>"
               + (table(["side", "D", "K base", "K transition", "gamma", "y_t0"], rows) if rows
                  else "<p class='no'>no Janssen fits</p>"))
    rows = []
    for side in sides:
        for e in sweep_figures.fit_side(fits, "velocity_scaling", side):
            for q in ("v_t", "v_o", "delta_v"):
                sc = e.get(q) or {}
                if isinstance(sc, dict):
                    rows.append([side, q] + [fmt_num(num((sc.get(k) or {}).get("mean_relative_spread")), 3)
                                             for k in ("sqrt_gD", "sqrt_gy_t")])
    out.append("<h3>Velocity scaling (mean relative spread of the scaled curves; 0 = perfect collapse)</h3>"
               + (table(["side", "velocity", "by sqrt(g D)", "by sqrt(g y_t0)"], rows, left=2) if rows
                  else "<p class='no'>no velocity-scaling numbers</p>"))
    return "\n".join(out)


# ---- the mu(I) calibration of a sweep --------------------------------------------------------------

def _same_rheology(ran: dict, calib: dict) -> bool:
    """Whether the mu(I) a continuum ran with is calibration.json's (to 1e-6 relative)."""
    for k in ("mu_s", "mu_2", "I0"):
        a, b = value_err(ran, k)[0], value_err(calib, k)[0]
        if math.isfinite(a) and math.isfinite(b) and abs(a - b) > 1e-6 * max(abs(a), abs(b)):
            return False
    return True


def _rheology_checks(sw: Sweep, notes: list[str]) -> None:
    """Notes on calibrated continua that did not run with calibration.json's parameters (a
    calibration redone after they ran, say): their numbers would not belong to the table shown."""
    calib = sw.calibration
    for p in sw.points:
        side = p.result.sides.get(CALIBRATED) if p.result is not None else None
        rh = (side.summary or {}).get("rheology") if side is not None else None
        if isinstance(rh, dict) and not _same_rheology(rh, calib):
            notes.append(f"point D = {fmt_num(p.orifice)}, H = {fmt_num(p.fill_height)}: the calibrated continuum "
                         f"ran with {rheology_text(rh)}, not those of calibration/calibration.json")
    rh = ((sw.compare or {}).get("calibrated") or {}).get("rheology")
    if isinstance(rh, dict) and not _same_rheology(rh, calib):
        notes.append("compare/summary.json's calibrated comparison records "
                     f"{rheology_text(rh)}, not those of calibration/calibration.json")


def calibration_facts(c: dict, lit: dict, lit_name: str) -> list[str]:
    """The fitted mu(I) beside the case's, and the fit's facts (calibration.json)."""
    params = table(["parameter", f"continuum mu(I) ({lit_name})", "calibrated ± stderr"],
                   [[k, fmt_pm(*value_err(lit, k)), fmt_pm(*value_err(c, k))] for k in ("mu_s", "mu_2", "I0")])
    rng = c.get("I_range")
    lo, hi = (rng + [None, None])[:2] if isinstance(rng, list) else (None, None)
    conv = c.get("converged")
    facts = [["model", str(c.get("model", "n/a"))],
             ["I range of the cells used", f"{fmt_num(num(lo), 3)} .. {fmt_num(num(hi), 3)}"],
             ["cells used", f"{c.get('cells_used', 'n/a')} of {c.get('cells_total', 'n/a')}"],
             ["chi2 / dof", f"{fmt_num(num(c.get('chi2_per_dof')), 3)} (chi2 {fmt_num(num(c.get('chi2')), 4)}, "
                            f"dof {c.get('dof', 'n/a')})"],
             ["weighted", {True: "yes (1 / stderr(mu)^2)", False: "no (covariance scaled by chi2/dof)"}.get(
                 c.get("weighted"), "n/a")],
             ["converged", agree_cell(conv) if conv is not None else "n/a"]]
    if conv is False and c.get("message"):
        facts.append(["fit message", str(c["message"])])
    source = c.get("source")
    return ([params, table(["", ""], facts)]
            + ([f"<details><summary>source (the DEM fields used)</summary><pre>{esc(source)}</pre></details>"]
               if source else []))


def calibration_figure(cal_dir: Path, c: dict, figdir: Path, notes: list[str]) -> list[str]:
    fig = calibration_figure_module.fig_mu_of_I(cal_dir, c, figdir)
    if isinstance(fig, str):
        notes.append(fig)
        return [f"<p class='no'>{esc(fig)}</p>"]
    return [embed(fig)]


def calibration_section(sw: Sweep, notes: list[str], figdir: Path | None = None) -> list[str]:
    """SWEEPDIR/calibration/calibration.json: the fitted mu(I) beside the case's, the fit's facts
    and the figure of the cells. Nothing for a sweep with neither a calibration nor a calibrated
    continuum."""
    where = sw.dir / "calibration" / "calibration.json"
    c = sw.calibration
    if c is None:
        if not sw.calibrated:
            return []
        notes.append(f"{where} is missing: the calibration the calibrated continuum used is not shown")
        return ["<h2>mu(I) calibration</h2>", f"<p class='no'>{esc(where)} is missing.</p>"]
    _rheology_checks(sw, notes)
    lit = (sw.compare or {}).get("rheology")
    lit = lit if isinstance(lit, dict) else {}
    return (["<h2>mu(I) calibration</h2>",
             f"<p>mu(I) = mu_s + (mu_2 - mu_s) I / (I0 + I) fitted to the DEM cells of the sweep's points "
             f"(<code>{esc(where.relative_to(sw.dir))}</code>); the calibrated continuum runs with these "
             "parameters (a point that did not is named under Status).</p>"]
            + calibration_facts(c, lit, lit.get("source", "the case"))
            + calibration_figure(sw.dir / "calibration", c, figdir or sw.dir / "figures", notes))


def result_calibration_section(res: Result, figdir: Path, notes: list[str], h: str) -> list[str]:
    """DIR/calibration/ of `siloflow calibrate` or `run --calibrated`: the fit and its figure;
    beside it the case's own mu(I) (compare/summary.json's rheology.case_rheology after
    `run --calibrated`, else the case's [rheology]). Nothing without calibration.json."""
    c = load_calibration(res.dir, notes)
    if c is None:
        return []
    rh = (res.compare or {}).get("rheology") if isinstance(res.compare, dict) else None
    if isinstance(rh, dict) and isinstance(rh.get("case_rheology"), dict):
        lit, name = rh["case_rheology"], "the case's, replaced by the calibration in this run"
    elif isinstance(rh, dict) and str(rh.get("source", "")).startswith("calibrated"):
        lit, name = {}, "not recorded: case.toml holds the calibrated values"  # an older run --calibrated
    else:
        lit, name = res.case.get("rheology", {}) or {}, "the case's [rheology]"
    return ([f"<{h}>mu(I) calibration</{h}>",
             "<p>mu(I) = mu_s + (mu_2 - mu_s) I / (I0 + I) fitted to this result's DEM cells "
             "(<code>calibration/</code>).</p>"]
            + calibration_facts(c, lit, name) + calibration_figure(res.dir / "calibration", c, figdir, notes))


# ---- a sweep with [sweep.vary]: everything per group -------------------------------------------

def _groups(obj: dict | None) -> list[dict]:
    """The "groups" of fits.json or compare/summary.json (the entries naming their varied values)."""
    return group_figures.compared_groups(obj)


def group_tables(sw: Sweep, notes: list[str], path: Path) -> list[str]:
    """For each group: its compared C', k, K_base, K_t and y_t0 and its fits, as the unvaried
    sweep's tables; the numbers are compare/summary.json's and fits.json's groups, as written."""
    keys = sw.varied_keys
    cmp = {json.dumps(g["varied"], sort_keys=True): g for g in _groups(sw.compare)}
    cal = {json.dumps(g["varied"], sort_keys=True): g
           for g in _groups(sw.compare.get("calibrated") if isinstance(sw.compare, dict) else None)}
    fits = _groups(sw.fits)
    if not fits:
        notes.append(f"{path / 'compare' / 'fits.json'} has no \"groups\" (a sweep with [sweep.vary] fits per group)")
    out = ["<h2>Fits per group</h2>",
           f"<p>One Beverloo fit over D and one Janssen fit over H for each combination of "
           f"{', '.join(f'<code>{esc(k)}</code>' for k in keys)}; y_t0: the mean over the fill heights "
           "of the Janssen orifice, its standard error their spread.</p>"]
    for g in fits:
        label = group_figures.varied_label(g["varied"], keys)
        key = json.dumps(g["varied"], sort_keys=True)
        c = cmp.get(key)
        out += [f"<h3>{esc(label)}</h3>",
                compare_table(c, None, notes, f"{path} group {label}") if c is not None
                else "<p class='no'>no compared numbers for this group in compare/summary.json</p>"]
        if key in cal:  # sweep --calibrated: DEM against the continuum with the calibrated mu(I)
            out += ["<p>DEM against the continuum with the DEM-calibrated mu(I):</p>",
                    _rows_table(compared_rows(cal[key]), "calibrated cont. ± err", "ratio cal./DEM")]
        out.append(fits_tables(g, path))
    return out


def group_sweep(sw: Sweep, group: dict) -> Sweep:
    """The points of one group of fits.json with that group's fits, for the paper's figures."""
    dirs = {sw.dir / str(d) for d in group.get("points", [])}
    return Sweep(sw.dir, [p for p in sw.points if p.dir in dirs], group, None, sw.spec, [], sw.calibration)


def sweep_figure_html(sw: Sweep, path: Path, notes: list[str]) -> list[str]:
    """The sweep's figures: for a varied sweep the group figures, then the paper's figures of its
    first group (a figure over points of different cases would mix them)."""
    body: list[str] = []
    figsweep = sw
    if sw.varied_keys:
        figs, skipped = group_figures.make_group_figures(sw.compare, sw.spec, path / "figures")
        body += [embed(f) for f in figs] + [f"<p class='no'>{esc(s)}</p>" for s in skipped]
        notes.extend(skipped)
        fits = _groups(sw.fits)
        if fits:
            figsweep = group_sweep(sw, fits[0])
            body.append(f"<p>The paper's figures below are those of the first group, "
                        f"<b>{esc(group_figures.varied_label(fits[0]['varied'], sw.varied_keys))}</b>.</p>")
    figs, skipped = sweep_figures.make_sweep_figures(figsweep, path / "figures")
    notes.extend(skipped)
    for f in figs:
        notes.extend(f.notes)
    return body + [embed(f) for f in figs] + [f"<p class='no'>{esc(s)}</p>" for s in skipped]


def representative(sw: Sweep):
    pts = [p for p in sw.points if p.result is not None]
    if not pts:
        return None
    return min(pts, key=lambda p: (abs(num(p.orifice) - 14.0) if math.isfinite(num(p.orifice)) else 1e9,
                                   abs(num(p.fill_height) - 250.0) if math.isfinite(num(p.fill_height)) else 1e9))


def sweep_report(path: Path) -> Path:
    sw = load_sweep(path)
    notes = list(sw.notes)
    for p in sw.points:
        for name, side in (p.result.sides.items() if p.result is not None else []):
            if name not in sw.sides:
                continue  # a continuum-only sweep has no DEM side by design
            if not side.present:
                notes.append(f"point D = {fmt_num(p.orifice)}, H = {fmt_num(p.fill_height)}: "
                             f"{side.label} results missing")
            elif side.fields is None:
                notes.append(f"point D = {fmt_num(p.orifice)}, H = {fmt_num(p.fill_height)}: "
                             f"{side.label} fields missing (no profiles for this point)")
        if sw.calibrated and p.result is not None and CALIBRATED not in p.result.sides:
            notes.append(f"point D = {fmt_num(p.orifice)}, H = {fmt_num(p.fill_height)}: "
                         f"{SIDE_LABEL[CALIBRATED]} results missing (no {CALIBRATED}/)")
    figure_html = sweep_figure_html(sw, path, notes)
    cal = calibrated_table(sw.compare) if not sw.varied_keys else None  # varied: in the group tables
    if sw.calibrated and cal is None and not sw.varied_keys:
        notes.append(f"{path / 'compare' / 'summary.json'} has no \"calibrated\" comparison")
    if sw.dem_run and not sw.varied_keys:
        body = ["<h2>Status</h2>", None,
                "<h2>Compared numbers (sweep)</h2>", compare_table(sw.compare, None, notes, str(path))]
    elif sw.dem_run:  # the compared numbers are in the tables per group
        body = ["<h2>Status</h2>", None]
    else:
        body = ["<h2>Status</h2>", None]
        # Without the DEM, what is "missing" on its side is the design, not a fault.
        figure_notes = [n for n in notes if not n.startswith("DEM:") and "DEM" not in n.split(":")[0]]
        notes[:] = figure_notes
    if cal is not None:
        body += ["<h2>Compared numbers (sweep): DEM against the continuum with the DEM-calibrated mu(I)</h2>", cal]
    body += calibration_section(sw, notes)
    body += verdict_section(sw.compare, path / "figures", notes, "h2", path,
                            {p.dir.name: p.result for p in sw.points if p.result is not None})
    body += (group_tables(sw, notes, path) if sw.varied_keys else ["<h2>Fits</h2>", fits_tables(sw.fits, path)])
    body += ["<h2>Points</h2>", points_table(sw), "<h2>Sweep figures</h2>"] + figure_html
    rep = representative(sw)
    if rep is not None:
        pnotes: list[str] = []
        body += [f"<h2>Representative point: D = {fmt_num(rep.orifice)}, H = {fmt_num(rep.fill_height)}</h2>",
                 f"<p class='small'>{esc(rep.dir)}</p>"]
        body += [presence(rep.result)] + result_body(rep.result, rep.dir / "figures", pnotes, heading_level=3)
        if not sw.dem_run:  # the point's comparison and DEM figures cannot exist
            pnotes = [n for n in pnotes if "DEM" not in n and "compare/summary.json" not in n
                      and "both sides" not in n]
        notes.extend(f"representative point: {n}" for n in pnotes)
    cases = []
    for p in sw.points:
        if p.result is not None and p.result.case_text is not None:
            cases.append(f"<details><summary>D = {fmt_num(p.orifice)}, H = {fmt_num(p.fill_height)} "
                         f"({esc(p.dir.name)})</summary><pre>{esc(p.result.case_text)}</pre></details>")
        else:
            cases.append(f"<p class='no'>D = {fmt_num(p.orifice)}, H = {fmt_num(p.fill_height)}: case.toml missing</p>")
    body += ["<h2>Cases as run</h2>"] + cases
    spec = sw.spec if isinstance(sw.spec, dict) else {}
    extra = {k: v for k, v in spec.items() if k != "points"}
    if extra:
        body += ["<h3>sweep.json (besides the points)</h3>", f"<pre>{esc(extra)}</pre>"]
    entries = [("this report", report_provenance()), ("compare/fits.json", provenance_of(sw.fits)),
               ("compare/summary.json", provenance_of(sw.compare))]
    for p in sw.points:
        if p.result is not None:
            entries += result_provenance(p.result, f"{p.dir.name}/")
    body += provenance_section(entries)
    body[1] = notes_box(notes)
    head = [f"<p>Sweep directory <code>{esc(path.resolve())}</code>, {len(sw.points)} points.</p>"]
    if not sw.dem_run:
        head.append("<p><b>Continuum-only sweep</b> (<code>sweep.dem = false</code>): no DEM and no "
                    "comparison; the fits and figures are the continuum model's own.</p>")
    if sw.calibrated:
        head.append("<p>Besides the continuum with the case's mu(I), this sweep has the continuum with the "
                    "mu(I) calibrated from its DEM fields (<code>continuum_calibrated/</code> in each point, "
                    "<code>calibration/</code>): its own compared numbers, fits, table columns (cal.) and "
                    "figure curves (dotted).</p>")
    out = path / "report.html"
    write_atomically(out, page(f"siloflow sweep report: {path.resolve().name}", head + body).encode("utf-8"))
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("dir", type=Path, help="result directory or sweep directory")
    a = p.parse_args(argv)
    try:
        if is_sweep_dir(a.dir):
            out = sweep_report(a.dir)
        elif is_result_dir(a.dir):
            out = single_report(a.dir)
        else:
            raise NotAResultDir(f"{a.dir} is neither a siloflow result directory (case.toml, dem/, "
                                "continuum/) nor a sweep directory (sweep.json)")
    except NotAResultDir as e:
        print(f"report.py: {e}", file=sys.stderr)
        return 2
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
