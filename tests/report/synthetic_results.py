"""Synthetic siloflow result and sweep directories for the report tests.

The fields are analytic, written with h5py in exactly the layout of compare/fields/field_io.cpp
(uint64 nx, ny; f64 x0, y0, dx, dy; /grid/x, /grid/y; /fields/<name> [ny][nx] with unit and
description; <name>_stderr marked by stderr_of; /profiles/<table>/<column> with unit, in creation
order; root attribute metadata_json). The velocity is
    v_y(x, y) = -(v_b + A exp(-y / L) c(x)) w(x),  c(x) = exp(-(x / (0.6 D))^2),
so |dv_y/dy| = (A / L) exp(-y / L) c(x) w(x) and the transition point is known in closed form:
    y_t(x) = L ln(A c(x) w(x) / (L critical)).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import h5py
import numpy as np

MU_W = 0.4
PHI = 0.84
C_PRIME, K_BEV = 1.46, 0.6
CAL = "continuum_calibrated"  # the continuum with the DEM-calibrated mu(I) (sweep --calibrated)
# Per side: velocity decay length factor and amplitude, Janssen K (field; base, transition), m_f
# factor. The calibrated continuum sits between the DEM and the literature continuum.
SIDE = {"dem": {"L": 1.0, "A": 3.0, "K": 0.57, "K_bt": (0.57, 0.62), "mf": 1.0},
        "continuum": {"L": 1.1, "A": 3.2, "K": 0.6, "K_bt": (0.6, 0.66), "mf": 1.05},
        CAL: {"L": 1.03, "A": 3.05, "K": 0.58, "K_bt": (0.58, 0.63), "mf": 1.01}}
# What calibration.json and the calibrated summaries hold (made-up, recognisable numbers).
CALIBRATION = {"mu_s": (0.3812, 0.0041), "mu_2": (0.6437, 0.0213), "I0": (0.2791, 0.0118),
               "I_range": [2.13e-4, 0.317], "cells_used": 1234, "cells_total": 4321, "chi2": 2710.4,
               "dof": 1231}
# What siloflow records of the code that made a result (compare/io/provenance.hpp).
PROVENANCE = {"siloflow_version": "0.1.0", "git_commit": "0123456789abcdef0123456789abcdef01234567",
              "git_dirty": "false", "build_type": "Release", "created_utc": "2026-01-02T03:04:05Z",
              "host": "synthetic-host"}
LITERATURE = {"mu_s": 0.3819, "mu_2": 0.6435, "I0": 0.279}  # the case's [rheology] (Jop et al.)
# A continuum summary's "stall" (continuum/continuum_run.cpp): a steady solve accepted in a limit cycle.
STALL = {"q_band_relative": 2.774e-4, "definition": "synthetic"}
# A continuum summary's "rheology" (continuum/rheology_mu_of_I.cpp, parameters()).
CONTINUUM_RHEOLOGY = {"model": "mu_of_I", **LITERATURE, "eta_min": 1.0, "eta_max": 1e4, "p_min": 1e-3,
                      "bulk_density": 0.84, "regularisation": "clamp"}


def janssen(depth, K, gamma=PHI, W=40.0, mu_w=MU_W):
    return gamma * W / (2 * mu_w * K) * (1 - np.exp(-2 * mu_w * K * np.asarray(depth, float) / W))


def case_json(W, D, H, name="synthetic"):
    return {"case": {"name": name, "description": f"synthetic W={W} D={D} H={H}", "source": "synthetic"},
            "silo": {"width": W, "orifice": D, "fill_height": H},
            "coarse_graining": {"width": 1.0, "critical_gradient": 0.01},
            "contact": {"wall_friction": MU_W, "friction": 0.4}}


def case_toml(W, D, H, name="synthetic"):
    return (f'[case]\nname = "{name}"\ndescription = "synthetic W={W} D={D} H={H}"\n\n'
            f"[silo]\nwidth = {W}\norifice = {D}\nfill_height = {H}\n\n"
            "[coarse_graining]\nwidth = 1.0\ncritical_gradient = 0.01\n")


def flow_params(D, side):
    L = 5.0 * D / 14.0 * SIDE[side]["L"]
    A = SIDE[side]["A"]
    return L, A


def make_fields(W, D, H, side):
    """Returns (x, y, fields {name: (value, unit, description, stderr or None)}, tables)."""
    nx, ny = int(round(W)), int(round(H))
    x = -W / 2 + np.arange(nx) + 0.5
    y = np.arange(ny) + 0.5
    X, Y = np.meshgrid(x, y)
    L, A = flow_params(D, side)
    c = np.exp(-(X / (0.6 * D)) ** 2)
    wall = 1 - (2 * X / W) ** 8
    vb = 0.15
    vy = -(vb + A * np.exp(-Y / L) * c) * wall
    dvy = (A / L) * np.exp(-Y / L) * c * wall
    vx = -0.3 * X / W * np.exp(-Y / L)
    dvy_dx = np.gradient(vy, x, axis=1)
    shear = np.sqrt(dvy ** 2 + dvy_dx ** 2) + 1e-5
    K = SIDE[side]["K"]
    p = janssen(H - Y, K, W=W) * (1 - 0.6 * np.exp(-Y / L) * c) + 0.05
    inertial = shear / np.sqrt(p)
    phi = PHI - 0.1 * np.exp(-Y / L) * c
    dem = side == "dem"

    def se(v, rel, absolute):
        return (rel * np.abs(v) + absolute) if dem else None

    f = {
        "phi": (phi, "1", "packing fraction", se(phi, 0.01, 0.002)),
        "density": (phi, "rho", "density", se(phi, 0.01, 0.002)),
        "vx": (vx, "sqrt(g d)", "x velocity", se(vx, 0.05, 0.005)),
        "vy": (vy, "sqrt(g d)", "y velocity", se(vy, 0.03, 0.01)),
        "sigma_xx": (0.9 * p, "rho g d", "stress xx", se(p, 0.03, 0.01)),
        "sigma_xy": (0.05 * p * X / W, "rho g d", "stress xy", se(p, 0.01, 0.01)),
        "sigma_yy": (1.1 * p, "rho g d", "stress yy", se(p, 0.03, 0.01)),
        "pressure": (p, "rho g d", "pressure", se(p, 0.03, 0.01)),
        "shear_rate": (shear, "sqrt(g/d)", "shear rate", se(shear, 0.05, 1e-4)),
        "inertial_number": (inertial, "1", "inertial number", se(inertial, 0.05, 1e-5)),
        "dvy_dy": (dvy, "sqrt(g/d)", "d v_y / d y", se(dvy, 0.05, 5e-4)),
        "mu_effective": (0.3 + 0.2 * inertial / (0.4 + inertial), "1", "mu", None),
    }
    # siloflow's derived fluidity (compare/fields/derived_fields.hpp, add_gammadot_over_mu).
    f["gammadot_over_mu"] = (shear / f["mu_effective"][0], "sqrt(g/d)", "granular fluidity g = gammadot / mu", None)
    if dem:
        f["sigma_k_yy"] = (0.01 * p, "rho g d", "kinetic stress yy", None)
        f["sigma_c_yy"] = (1.09 * p, "rho g d", "contact stress yy", None)
    base_x = x.copy()
    base = janssen(H, K, W=W) * (1 + 0.15 * np.tanh((np.abs(x) - D / 2) / 3))
    base[np.abs(x) < D / 2] = np.nan
    tables = {"base_stress": [("x", base_x, "d"), ("sigma_yy", base, "rho g d")]}
    if dem:
        tables["base_stress"].append(("sigma_yy_stderr", 0.03 * base, "rho g d"))
    # Both sides write y_t(x) (continuum_run.cpp and dem_run.cpp), here in its closed form.
    cx = x[np.abs(x) < D / 2]
    cc = np.exp(-(cx / (0.6 * D)) ** 2) * (1 - (2 * cx / W) ** 8)
    yt = L * np.log(A * cc / (L * 0.01))
    vt = -(vb + A * np.exp(-yt / L) * cc) * (1 - (2 * cx / W) ** 8)
    vo = -(vb + A * np.exp(-0.5 / L) * cc) * (1 - (2 * cx / W) ** 8)
    st = 1.1 * (janssen(H - yt, K, W=W) * (1 - 0.6 * np.exp(-yt / L) * cc) + 0.05)
    tables["transition"] = [("x", cx, "d"), ("y_t", yt, "d"), ("v_y_at_y_t", vt, "sqrt(g d)"),
                            ("v_y_outlet", vo, "sqrt(g d)"), ("sigma_yy_at_y_t", st, "rho g d")]
    # The outlet profile (compare/fields/outlet_profile.hpp): row 0 over |x| < D/2.
    inside = np.abs(x) < D / 2
    ophi, ovy = phi[0, inside], vy[0, inside]
    tables["outlet"] = [("x", cx, "d"), ("phi", ophi, "1"), ("v_y", ovy, "sqrt(g d)"),
                        ("flux_density", ophi * ovy, "rho sqrt(g d)")]
    if dem:
        tables["outlet"][2:2] = [("phi_stderr", 0.01 * ophi + 0.002, "1")]
        tables["outlet"].insert(4, ("v_y_stderr", 0.03 * np.abs(ovy) + 0.01, "sqrt(g d)"))
        tables["outlet"].append(("flux_density_stderr", 0.03 * np.abs(ophi * ovy), "rho sqrt(g d)"))
    return x, y, f, tables


def outlet_numbers(W, D, H, side):
    """A side's summary "outlet" as siloflow writes it, from the synthetic outlet table."""
    _, _, _, tables = make_fields(W, D, H, side)
    t = {name: data for name, data, _ in tables["outlet"]}
    q, v = float(np.sum(t["flux_density"])), float(np.sum(t["v_y"]))
    o = {"flux": q, "velocity_integral": v, "phi_flux_weighted": q / v, "v_y_mean": v / len(t["x"]),
         "columns": len(t["x"]), "width": float(len(t["x"])), "y": 0.5, "phi_source": "the field phi"}
    if side == "dem":
        for k in ("flux", "velocity_integral", "phi_flux_weighted", "v_y_mean"):
            o[k + "_stderr"] = 0.01 * abs(o[k])
    return o


def outlet_comparison(W, D, H):
    """compare/summary.json's "outlet" (compare/side_by_side.cpp, compare_outlets)."""
    d, c = outlet_numbers(W, D, H, "dem"), outlet_numbers(W, D, H, "continuum")
    o = {k: {"dem": {"value": d[k], "stderr": d[k + "_stderr"]}, "continuum": {"value": c[k], "stderr": None},
             "ratio": c[k] / d[k], "agree": False}
         for k in ("flux", "phi_flux_weighted", "v_y_mean", "velocity_integral")}
    fr = c["flux"] / d["flux"]
    rho = c["phi_flux_weighted"] / d["phi_flux_weighted"]
    vel = c["velocity_integral"] / d["velocity_integral"]
    o["decomposition"] = {"flux_ratio": {"value": fr, "stderr": 0.01 * fr},
                          "density_factor": {"value": rho, "stderr": 0.01 * rho},
                          "velocity_factor": {"value": vel, "stderr": 0.01 * vel},
                          "product_minus_flux_ratio": rho * vel - fr, "definition": "synthetic"}
    o["definition"] = "synthetic outlet definition"
    return o


def write_fields_h5(path, W, D, H, side, metadata):
    x, y, fields, tables = make_fields(W, D, H, side)
    path.parent.mkdir(parents=True, exist_ok=True)
    vlen = h5py.string_dtype("utf-8")
    with h5py.File(path, "w", track_order=True) as f:
        f.attrs.create("metadata_json", json.dumps(metadata), dtype=vlen)
        g = f.create_group("grid")
        g.attrs.create("nx", len(x), dtype="<u8")
        g.attrs.create("ny", len(y), dtype="<u8")
        for k, v in (("x0", -W / 2), ("y0", 0.0), ("dx", 1.0), ("dy", 1.0)):
            g.attrs.create(k, v, dtype="<f8")
        for k, v in (("x", x), ("y", y)):
            ds = g.create_dataset(k, data=v, dtype="<f8")
            ds.attrs.create("unit", "d", dtype=vlen)
        fg = f.create_group("fields", track_order=True)
        for name, (value, unit, desc, err) in fields.items():
            ds = fg.create_dataset(name, data=value, dtype="<f8")
            ds.attrs.create("unit", unit, dtype=vlen)
            ds.attrs.create("description", desc, dtype=vlen)
            if err is not None:
                es = fg.create_dataset(name + "_stderr", data=err, dtype="<f8")
                es.attrs.create("unit", unit, dtype=vlen)
                es.attrs.create("description", "standard error of " + name, dtype=vlen)
                es.attrs.create("stderr_of", name, dtype=vlen)
        pg = f.create_group("profiles", track_order=True)
        for tname, cols in tables.items():
            tg = pg.create_group(tname, track_order=True)
            for cname, data, unit in cols:
                ds = tg.create_dataset(cname, data=data, dtype="<f8")
                ds.attrs.create("unit", unit, dtype=vlen)
    return fields, tables


def point_numbers(W, D, H, side):
    L, A = flow_params(D, side)
    yt0 = L * math.log(A / (L * 0.01))
    K_b, K_t = SIDE[side]["K_bt"]
    sat = 1 - math.exp(-H / 60.0)
    return {
        "mass_flow_rate": C_PRIME * PHI * (D - K_BEV) ** 1.5 * sat * SIDE[side]["mf"],
        "y_t_axis": yt0,
        "sigma_yy_base_mean": float(janssen(H, K_b, W=W)),
        "sigma_yy_at_y_t_axis": float(janssen(H - yt0, K_t, W=W)),
        "phi_bulk": PHI,
    }


def make_result_dir(d: Path, W=40.0, D=14.0, H=60.0, sides=("dem", "continuum"), compare=True):
    d.mkdir(parents=True, exist_ok=True)
    (d / "case.toml").write_text(case_toml(W, D, H))
    cj = case_json(W, D, H)
    numbers = {}
    for side in sides:
        nums = point_numbers(W, D, H, side)
        numbers[side] = nums
        s = dict(nums)
        for k, v in nums.items():
            s[k + "_stderr"] = 0.02 * v if side == "dem" else None
        s["case"] = cj
        s["provenance"] = PROVENANCE
        if side == CAL:  # what siloflow adds to the calibrated continuum's summary
            s["rheology"] = CONTINUUM_RHEOLOGY | rheology_note()
        elif side != "dem":
            s["rheology"] = dict(CONTINUUM_RHEOLOGY)
        if side != "dem":  # the literature continuum accepted in a limit cycle, the calibrated one converged
            s["stall"] = STALL if side == "continuum" else None
        s["outlet"] = outlet_numbers(W, D, H, side)
        (d / side).mkdir(exist_ok=True)
        (d / side / "summary.json").write_text(json.dumps(s, indent=2))
        write_fields_h5(d / side / "fields.h5", W, D, H, side, {"case": cj})
    if compare:
        cmp = {}
        for q in ("mass_flow_rate", "y_t_axis", "sigma_yy_base_mean", "sigma_yy_at_y_t_axis"):
            dv = numbers.get("dem", {}).get(q)
            cv = numbers.get("continuum", {}).get(q)
            entry = {"dem": {"value": dv, "stderr": 0.02 * dv if dv else None},
                     "continuum": {"value": cv, "stderr": None}}
            entry["ratio"] = cv / dv if dv and cv else None
            entry["agree"] = bool(dv and cv and abs(cv - dv) <= 2 * 0.02 * dv)
            cmp[q] = entry
        if "dem" in sides and "continuum" in sides:
            cmp["outlet"] = outlet_comparison(W, D, H)
        (d / "compare").mkdir(exist_ok=True)
        (d / "compare" / "summary.json").write_text(json.dumps(cmp, indent=2))
    return numbers


def rheology_note(source="calibrated from the sweep's DEM fields (calibration/)"):
    return {"source": source, **{k: CALIBRATION[k][0] for k in ("mu_s", "mu_2", "I0")}}


def calibration_json():
    """SWEEPDIR/calibration/calibration.json as `siloflow calibrate` writes it."""
    c = CALIBRATION
    return {"model": "mu(I) = mu_s + (mu_2 - mu_s) I / (I0 + I)",
            "source": "points/D10_H100/dem/fields.h5, points/D14_H100/dem/fields.h5",
            "sources": ["points/D10_H100/dem/fields.h5", "points/D14_H100/dem/fields.h5"],
            **{k: {"value": c[k][0], "stderr": c[k][1]} for k in ("mu_s", "mu_2", "I0")},
            "I_range": c["I_range"], "cells_used": c["cells_used"], "cells_total": c["cells_total"],
            "chi2": c["chi2"], "dof": c["dof"], "chi2_per_dof": c["chi2"] / c["dof"], "weighted": True,
            "converged": True, "selection": {"min_phi": 0.5, "min_pressure": 0.5, "min_I": 1e-4, "max_I": 1.0,
                                             "wall_margin": 1.5, "rule": "synthetic"},
            "case_rheology": dict(LITERATURE), "curves": mu_of_I_curves()}


def mu_of_I_curves():
    """calibration.json's curves: what the C++ side evaluates (calibration.cpp), here as a fixture."""
    I = np.logspace(math.log10(CALIBRATION["I_range"][0]), math.log10(CALIBRATION["I_range"][1]), 200)

    def mu(mu_s, mu_2, I0):
        return (mu_s + (mu_2 - mu_s) * I / (I0 + I)).tolist()

    return {"I": I.tolist(), "mu_fit": mu(*(CALIBRATION[k][0] for k in ("mu_s", "mu_2", "I0"))),
            "mu_case": mu(*(LITERATURE[k] for k in ("mu_s", "mu_2", "I0")))}


def janssen_curve(K, offset, H_max, W):
    """fits.json's Janssen curve (sweep_fits.cpp's add_janssen_curve), as a fixture."""
    H = np.linspace(offset, 1.05 * H_max, 200)
    return {"H": H.tolist(), "sigma_yy": janssen(H - offset, K, W=W).tolist()}


def calibration_cells(n: int = 600, seed: int = 3) -> np.ndarray:
    """(I, mu, mu_stderr, source) rows on the CALIBRATION law with noise of 0.02, I log-uniform
    over its I_range, sources alternating between the two fields files of calibration_json()."""
    rng = np.random.default_rng(seed)
    lo, hi = CALIBRATION["I_range"]
    I = 10.0 ** rng.uniform(np.log10(lo), np.log10(hi), n)
    ms, m2, i0 = (CALIBRATION[k][0] for k in ("mu_s", "mu_2", "I0"))
    mu = ms + (m2 - ms) * I / (i0 + I) + rng.normal(0, 0.02, n)
    return np.column_stack([I, mu, np.full(n, 0.02), np.arange(n) % 2])


def write_calibration(sd: Path) -> None:
    """calibration.json, rheology.toml and cells.csv as `siloflow calibrate` writes them."""
    (sd / "calibration").mkdir(parents=True, exist_ok=True)
    (sd / "calibration" / "calibration.json").write_text(json.dumps(calibration_json(), indent=2))
    rows = "".join(f"{i!r},{m!r},{e!r},{int(k)}\n" for i, m, e, k in calibration_cells())
    (sd / "calibration" / "cells.csv").write_text("I,mu,mu_stderr,source\n" + rows)
    (sd / "calibration" / "rheology.toml").write_text(
        "# mu(I) calibrated by siloflow (synthetic)\n[rheology]\n"
        + "".join(f"{k} = {CALIBRATION[k][0]}  # +- {CALIBRATION[k][1]}\n" for k in ("mu_s", "mu_2", "I0")))


# The calibrated comparison: C', k, K of the calibrated continuum against the DEM.
CAL_COMPARED = {"C_prime": (1.47, 0.03, True), "k": (0.6, 0.2, True), "K_base": (0.58, 0.01, True),
                "K_transition": (0.63, 0.02, True)}


def pm(v, e):
    return {"value": v, "stderr": e}


def fits_json(pts, sides, W):
    """fits.json's beverloo, janssen and velocity_scaling entries over the points (D, H)."""
    H_MAX = max(H for _, H in pts)
    fits = {
        "beverloo": {
            side: [{"fill_height": 100.0, "C_prime": pm(SIDE[side]["mf"] * C_PRIME * (1 - math.exp(-100 / 60)), 0.03),
                    "k": pm(K_BEV, 0.2), "phi0": PHI, "n_points": 3}]
            for side in sides
        },
        "janssen": {
            side: {"orifice": 14.0, "gamma": PHI, "W": W, "mu_w": MU_W,
                   "y_t0": point_numbers(W, 14.0, 100.0, side)["y_t_axis"],
                   "base": {"K": pm(SIDE[side]["K_bt"][0], 0.01),
                            "curve": janssen_curve(SIDE[side]["K_bt"][0], 0.0, H_MAX, W)},
                   "transition": {"K": pm(SIDE[side]["K_bt"][1], 0.02),
                                  "curve": janssen_curve(SIDE[side]["K_bt"][1],
                                                         point_numbers(W, 14.0, 100.0, side)["y_t_axis"], H_MAX, W)}}
            for side in sides
        },
        "velocity_scaling": {
            side: {"fill_height": 100.0,
                   "v_t": {"sqrt_gD": {"mean_relative_spread": 0.2}, "sqrt_gy_t": {"mean_relative_spread": 0.15}},
                   "v_o": {"sqrt_gD": {"mean_relative_spread": 0.03}, "sqrt_gy_t": {"mean_relative_spread": 0.1}},
                   "delta_v": {"sqrt_gD": {"mean_relative_spread": 0.12}, "sqrt_gy_t": {"mean_relative_spread": 0.04}}}
            for side in sides
        },
    }
    return fits


def make_sweep_dir(sd: Path, W=40.0, points=None, calibrated=False, dem=True):
    """Default points: a Janssen arm D = 14, H = 50, 100, 150 and a Beverloo arm H = 100,
    D = 10, 12, 14 (sharing D = 14, H = 100); `points` = [(D, H), ...] replaces them.
    calibrated: as `siloflow sweep --calibrated` writes it: every point has continuum_calibrated/,
    fits.json and summary.json their continuum_calibrated entries and "calibrated" comparison,
    and SWEEPDIR/calibration/ the calibration. dem=False: a continuum-only sweep (sweep.dem = false):
    no DEM side and no point comparison, sweep.json's "dem": false, fits of the continuum alone."""
    sd.mkdir(parents=True, exist_ok=True)
    pts = sorted(set(points) if points else {(14.0, 50.0), (14.0, 100.0), (14.0, 150.0), (10.0, 100.0),
                                              (12.0, 100.0)})
    sides = (("dem", "continuum") if dem else ("continuum",)) + ((CAL,) if calibrated else ())
    listing = []
    for D, H in pts:
        rel = f"points/D{D:g}_H{H:g}"
        make_result_dir(sd / rel, W, D, H, sides=sides, compare=dem)
        listing.append({"orifice": D, "fill_height": H, "dir": rel})
    (sd / "sweep.json").write_text(json.dumps({"base_case": "synthetic.toml", "points": listing, "dem": dem},
                                              indent=2))

    fits = fits_json(pts, sides, W)
    (sd / "compare").mkdir(exist_ok=True)
    (sd / "compare" / "fits.json").write_text(json.dumps(fits, indent=2))
    cmp = {"C_prime": {"dem": pm(1.46, 0.03), "continuum": pm(1.53, 0.03), "ratio": 1.048, "agree": False},
           "k": {"dem": pm(0.6, 0.2), "continuum": pm(0.6, 0.2), "ratio": 1.0, "agree": True},
           "K_base": {"dem": pm(0.57, 0.01), "continuum": pm(0.6, 0.01), "ratio": 1.053, "agree": False},
           "K_transition": {"dem": pm(0.62, 0.02), "continuum": pm(0.66, 0.02), "ratio": 1.065, "agree": False}}
    if calibrated:
        cmp["rheology"] = rheology_note("the case's [rheology]") | LITERATURE
        cal = {q: {"dem": cmp[q]["dem"], "continuum": pm(v, e), "ratio": v / cmp[q]["dem"]["value"], "agree": a}
               for q, (v, e, a) in CAL_COMPARED.items()}
        cal["agreement_criterion"] = "|continuum - DEM| <= 2 sqrt(stderr_DEM^2 + stderr_continuum^2)"
        cal["K_base_by_orifice"] = {"D=14.0": cal["K_base"]}
        cal["rheology"] = rheology_note()
        cmp["calibrated"] = cal
        write_calibration(sd)
    if not dem:
        cmp = {}  # nothing compared without the DEM
    (sd / "compare" / "summary.json").write_text(json.dumps(cmp, indent=2))
    return pts


VARIED_KEYS = ("contact.tangential_damping_ratio", "contact.wall_tangential_damping_ratio")
VARIED_COMBOS = [(a, b) for a in (0.3, 1.0, 3.0) for b in (1.0, 10.0)]


def varied_c_prime(g: int) -> float:
    """The DEM C' of group g in make_varied_sweep_dir's compare/summary.json."""
    return 1.40 + 0.05 * g


def make_varied_sweep_dir(sd: Path, W=40.0):
    """A sweep with [sweep.vary] as siloflow writes it: the product of VARIED_KEYS' values
    VARIED_COMBOS, each group the points of make_sweep_dir (named with the varied values), its fits
    and its compared C', k, K_base, K_t and y_t0 in fits.json's and compare/summary.json's
    "groups"; group g's DEM C' is varied_c_prime(g)."""
    sd.mkdir(parents=True, exist_ok=True)
    pts = [(14.0, 50.0), (14.0, 100.0), (14.0, 150.0), (10.0, 100.0), (12.0, 100.0)]
    listing, fit_groups, cmp_groups = [], [], []
    for g, (a, b) in enumerate(VARIED_COMBOS):
        varied = {VARIED_KEYS[0]: a, VARIED_KEYS[1]: b}
        rels = []
        for D, H in pts:
            rel = f"points/H{H:g}_D{D:g}_tangential_damping_ratio_{a:g}_wall_tangential_damping_ratio_{b:g}"
            make_result_dir(sd / rel, W, D, H)
            listing.append({"orifice": D, "fill_height": H, "dir": rel, "varied": varied, "done": True})
            rels.append(rel)
        fit_groups.append({"varied": varied, "points": rels, **fits_json(pts, ("dem", "continuum"), W)})
        cmp_groups.append({"varied": varied,
                           "C_prime": {"dem": pm(varied_c_prime(g), 0.02), "continuum": pm(1.5, 0.03), "ratio": 1.0},
                           "k": {"dem": pm(0.5 + 0.1 * g, 0.1), "continuum": pm(0.6, 0.1)},
                           "K_base": {"dem": pm(0.3 + 0.02 * g, 0.01), "continuum": pm(0.6, 0.01)},
                           "K_transition": {"dem": pm(0.8 - 0.02 * g, 0.02), "continuum": pm(0.66, 0.02)},
                           "y_t0": {"dem": pm(22.0 + g, 0.5), "continuum": pm(25.0, None), "orifice": 14.0}})
    spec = {"base_case": "synthetic.toml", "points": listing, "dem": True, "combine": "product",
            "vary": [{"key": k, "values": sorted({c[i] for c in VARIED_COMBOS})} for i, k in enumerate(VARIED_KEYS)]}
    (sd / "sweep.json").write_text(json.dumps(spec, indent=2))
    (sd / "compare").mkdir(exist_ok=True)
    (sd / "compare" / "fits.json").write_text(json.dumps({"groups": fit_groups}, indent=2))
    (sd / "compare" / "summary.json").write_text(json.dumps({"groups": cmp_groups}, indent=2))
    return pts


if __name__ == "__main__":  # build a synthetic result and sweep for looking at the figures
    import sys

    root = Path(sys.argv[1] if len(sys.argv) > 1 else "/tmp/siloflow_synthetic")
    make_result_dir(root / "case", H=80.0)
    make_result_dir(root / "dem_only", H=60.0, sides=("dem",), compare=False)
    make_sweep_dir(root / "sweep")
    make_sweep_dir(root / "sweep_calibrated", calibrated=True)
    make_varied_sweep_dir(root / "sweep_varied")
    print(root)


def verdict(points=((9.0, 250.0), (14.0, 250.0)), first_name=None):
    """A verdict as siloflow writes it into compare/summary.json (compare/calibration/verdict.hpp):
    two runs, the discharge-calibrated one ranked first. `first_name` names the first point (a
    result directory's verdict names its one point by the directory's name)."""
    def q(d, c, de=0.5, ce=0.4):
        comb = (de ** 2 + ce ** 2) ** 0.5
        return {"dem": {"value": d, "stderr": de}, "continuum": {"value": c, "stderr": None,
                                                                  "discretisation_error": ce},
                "ratio": c / d, "difference": c - d, "combined_error": comb, "agree": abs(c - d) <= 2 * comb}

    def run(label, kind, scale, chi2):
        pts = [{"point": first_name if k == 0 and first_name else f"H{H:g}_D{D:g}", "orifice": D, "fill_height": H,
                "mass_flow_rate": q(1.4 * D ** 1.5, scale * 1.4 * D ** 1.5), "y_t_axis": q(20.0, 23.0),
                "sigma_yy_at_y_t_axis": q(30.0, 15.0), "sigma_yy_base_mean": q(80.0, 45.0)} for k, (D, H) in enumerate(points)]
        return {"label": label, "model": "nonlocal", "kind": kind, "parameters": {"rheology.mu_2": 0.7},
                "source": "synthetic", "points": pts, "fits": {"C_prime": q(1.41, 1.55, 0.02, 0.01)},
                "chi2": chi2, "chi2_terms": 8, "chi2_per_term": chi2 / 8, "chi2_mass_flow_rate": chi2 / 2,
                "agreeing": 3, "compared": 8,
                "goal": {"m_f_within_3_percent": scale < 1.03, "y_t0_within_2_d": False,
                         "K_within_15_percent": None}}
    runs = [run("nonlocal (case parameters)", "case", 1.2, 400.0),
            run("nonlocal (discharge-calibrated)", "discharge", 1.01, 90.0)]
    # The model curves siloflow samples (continuum/rheology_curves.hpp): the nonlocal local law
    # mu_s + b I and its constant bulk density; the second run's sampling refused.
    grid = [10.0 ** (-4 + k / 10) for k in range(51)]
    runs[0]["curves"] = {"I": grid, "mu": [0.32 + 0.7 * i for i in grid], "phi": [0.84] * len(grid)}
    runs[1]["curves"] = None
    runs[1]["curves_error"] = "synthetic refusal of the model"
    return {"criterion": "synthetic criterion", "goal_definition": "synthetic goal",
            "chi2_definition": "synthetic chi2", "runs": runs,
            "ranking": ["nonlocal (discharge-calibrated)", "nonlocal (case parameters)"],
            "calibration_consistency": [
                {"model": "nonlocal", "status": "inconsistent", "criterion": "synthetic consistency criterion",
                 "cell_calibration": "calibration/nonlocal/cells/calibration.json", "largest_abs_z": 6.0,
                 "held": [], "parameters": [{"key": "rheology.mu_2", "cells": 0.7, "cells_stderr": 0.03,
                                             "discharge": 1.0, "discharge_stderr": 0.04, "difference": 0.3,
                                             "relative_difference": 0.3 / 0.7, "z": 6.0,
                                             "consistent": False}]}]}


def write_cells_csv(d: Path, model: str = "nonlocal", n: int = 400, seed: int = 3) -> Path:
    """DIR/calibration/MODEL/cells/cells.csv as siloflow's cell calibration writes it (the columns
    of compare/calibration/cell_calibration.cpp), flowing cells scattered about a mu(I) law."""
    rng = np.random.default_rng(seed)
    path = Path(d) / "calibration" / model / "cells" / "cells.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    I = 10.0 ** rng.uniform(-3.5, 0.0, n)
    mu = 0.25 + 0.3 * I / (0.2 + I) + rng.normal(0, 0.03, n)
    phi = 0.84 - 0.2 * I / (0.5 + I) + rng.normal(0, 0.01, n)
    lines = ["source,x,y,I,mu,mu_stderr,gammadot,gammadot_stderr,phi,phi_stderr,P,P_stderr,g,lap_g,g_loc,nonlocal"]
    for k in range(n):
        lines.append(f"0,{k % 40 - 19.5},{k // 40 + 1.5},{I[k]!r},{mu[k]!r},0.03,{I[k] * 10!r},0.01,{phi[k]!r},"
                     f"0.01,100,5,{I[k] * 10 / mu[k]!r},,,")
    path.write_text("\n".join(lines) + "\n")
    return path
