#!/usr/bin/python3
"""Figures of a sweep with [sweep.vary]: the fitted C', k, K_base, K_t and y_t0 of every group
(one combination of varied values) against each varied key.

Reads only what siloflow computed: compare/summary.json's "groups" (each with its "varied" values
and the compared C_prime, k, K_base, K_transition and y_t0, DEM and continuum, value and standard
error). Writes FIGDIR/groups_<key>.png for each varied key: five panels, one line per combination
of the other varied keys, DEM solid with error bars, continuum dashed. A numeric key spanning a
factor of ten or more is drawn on a log axis; a string or boolean key at evenly spaced ticks.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from plotkit import Figure, missing_text, plt, save
from siloflow_io import SIDE_SHORT, value_err

QUANTITIES = (("C_prime", "$C'$"), ("k", "$k$ / d"), ("K_base", r"$K_{base}$"),
              ("K_transition", "$K_t$"), ("y_t0", r"$y_t^0$ / d"))
GROUP_SIDES = ("dem", "continuum")  # the sides compare/summary.json's groups compare
LS = {"dem": "-", "continuum": "--"}
PREFIX = "groups_"


def value_text(v) -> str:
    """A varied value as siloflow writes it in point names (sweep_value_text)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        f = float(v)
        return str(int(f)) if f.is_integer() and abs(f) < 1e16 else repr(f)  # the shortest exact form
    return str(v)


def varied_label(varied: dict, keys: list[str]) -> str:
    return ", ".join(f"{k} = {value_text(varied.get(k))}" for k in keys if k in varied) or "(none)"


def compared_groups(compare: dict | None) -> list[dict]:
    """compare/summary.json's "groups" entries that name their varied values."""
    groups = compare.get("groups") if isinstance(compare, dict) else None
    return [g for g in groups if isinstance(g, dict) and isinstance(g.get("varied"), dict)] \
        if isinstance(groups, list) else []


def varied_keys(spec: dict, groups: list[dict]) -> list[str]:
    """The varied keys in the sweep file's order (sweep.json "vary"), else as the groups name them."""
    keys = [a.get("key") for a in spec.get("vary", []) if isinstance(a, dict)] if isinstance(spec, dict) else []
    keys = [k for k in keys if isinstance(k, str)]
    for g in groups:
        keys += [k for k in g["varied"] if k not in keys]
    return keys


def _axis(ax, values: list) -> dict:
    """x position of each value; numbers at themselves (log when they span 10x), others at ticks."""
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        pos = {v: float(v) for v in values}
        xs = sorted({p for p in pos.values() if math.isfinite(p)})
        if xs and min(xs) > 0 and max(xs) >= 10 * min(xs):
            ax.set_xscale("log")
            ax.minorticks_off()
        ax.set_xticks(xs, [value_text(x) for x in xs])  # the swept values themselves
        return pos
    order = list(dict.fromkeys(values))
    ax.set_xticks(range(len(order)), [value_text(v) for v in order])
    return {v: float(k) for k, v in enumerate(order)}


def key_figure(key: str, keys: list[str], groups: list[dict], out: Path) -> Figure:
    others = [k for k in keys if k != key]
    lines: dict[str, list[dict]] = {}
    for g in groups:
        if key in g["varied"]:
            lines.setdefault(varied_label(g["varied"], others), []).append(g)
    values = [g["varied"][key] for gs in lines.values() for g in gs]
    fig, axes = plt.subplots(1, len(QUANTITIES), figsize=(4.2 * len(QUANTITIES), 4.2))
    cmap = plt.get_cmap("viridis")
    notes = []
    for ax, (q, label) in zip(axes, QUANTITIES):
        pos = _axis(ax, values)
        drawn = False
        for n, (other, gs) in enumerate(lines.items()):
            gs = sorted(gs, key=lambda g: pos[g["varied"][key]])
            x = np.array([pos[g["varied"][key]] for g in gs])
            colour = cmap(0.85 * n / max(len(lines) - 1, 1))
            for side in GROUP_SIDES:
                ve = np.array([value_err(g.get(q), side) for g in gs], float)
                if not np.isfinite(ve[:, 0]).any():
                    continue
                err = np.where(np.isfinite(ve[:, 1]), ve[:, 1], 0.0) if np.isfinite(ve[:, 1]).any() else None
                ax.errorbar(x, ve[:, 0], yerr=err, color=colour, ls=LS[side], marker="o", ms=5,
                            mfc=None if side == "dem" else "white", capsize=2, lw=1.2,
                            label=f"{SIDE_SHORT[side]}" + (f", {other}" if others else ""))
                drawn = True
        if not drawn:
            missing_text(ax, f"no {q} in compare/summary.json's groups")
            notes.append(f"{q}: no group has a value")
            continue
        ax.set_xlabel(key)
        ax.set_ylabel(label)
        ax.set_title(label, fontsize=10)
    handles, labels = axes[0].get_legend_handles_labels()
    if handles:  # under the panels, where it hides no point
        fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=min(len(labels), 4),
                   fontsize=8)
    fig.suptitle(f"Fitted quantities against {key} (one point per group; errors: the fits' standard errors)",
                 y=1.03)
    fig.tight_layout()  # the notes are in the panels and the report, not under the legend
    return Figure(save(fig, out / f"{PREFIX}{key}.png"), f"Fits against {key}",
                  f"C' and k (Beverloo, at the group's representative fill height), K_base and K_t "
                  f"(Janssen, at its representative orifice) and y_t0 (the mean over that orifice's fill "
                  f"heights, its standard error over them) of each group against {key}, from "
                  "compare/summary.json's groups; DEM solid with filled markers, continuum dashed"
                  + (f"; one line per value of {', '.join(others)}." if others else "."), notes)


def make_group_figures(compare: dict | None, spec: dict, out: Path) -> tuple[list[Figure], list[str]]:
    """One figure per varied key; removes group figures of keys no longer varied (a stale figure
    must not pass for a current one). Returns the figures and the notes of those not drawn."""
    out = Path(out)
    groups = compared_groups(compare)
    keys = varied_keys(spec, groups)
    written, skipped = [], []
    if keys and not groups:
        skipped.append("group figures not drawn: compare/summary.json has no \"groups\"")
    elif groups:
        out.mkdir(parents=True, exist_ok=True)
        written = [key_figure(k, keys, groups, out) for k in keys]
    drawn = {Path(f.path).name for f in written}
    for stale in out.glob(f"{PREFIX}*.png") if out.is_dir() else []:
        if stale.name not in drawn:
            stale.unlink()
    return written, skipped

