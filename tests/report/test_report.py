#!/usr/bin/python3
"""Tests of compare/report (figures.py, sweep_figures.py, report.py) on synthetic results.

Builds, in a temporary directory, result directories whose fields.h5 follow the layout of
compare/fields/field_io.cpp exactly (written with h5py, analytic fields; synthetic_results.py):
a complete one (DEM + continuum + compare), one without the continuum, one whose fields.h5 files
are corrupt, a five-point sweep with fits, the same sweep run with --calibrated (a third side,
continuum_calibrated/, with its fits, comparison and calibration.json), and a fill-height-only sweep.
Runs the three scripts as a user would and checks:
  * every expected PNG exists, is a real image (size, many colours, not blank);
  * report.html embeds each figure (base64 equal to the PNG file), has the numbers table with
    DEM +- err, continuum +- err, ratio and agree, the case.toml text, and no external assets;
  * a missing continuum side or an unreadable fields file is reported (in the report and under the figures),
    and is not fatal; the difference maps are then absent and named as not drawn;
  * the sweep report has the fits, the points and the sweep figures (the paper's Figs. 6-11);
  * a calibrated sweep's report adds the DEM-against-calibrated-continuum table, the calibration
    (mu_s, mu_2, I0 with errors, I range, cells, chi2/dof), the calibrated side in the fits, points
    and figures; a sweep without it shows none of that (its figures keep their layout);
  * exit code 2, naming the path, for a directory that is not a result;
  * no temporary files are left behind;
  * y_t(x) is the fields file's table, not recomputed (a file without it is named, with the fix);
  * the provenance of the results and of the report is shown.
Run: /usr/bin/python3 tests/report/test_report.py   (ctest: test_report, label unit)
"""

from __future__ import annotations

import base64
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
REPORT = ROOT / "compare" / "report"
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(REPORT))

import numpy as np  # noqa: E402

import synthetic_results as syn  # noqa: E402

PYTHON = "/usr/bin/python3" if Path("/usr/bin/python3").exists() else sys.executable
SINGLE_PNGS = ["fig2_velocity.png", "fig3_inertial_shear.png", "fig4_transition_point.png",
               "fig5_stress_transition_base.png", "outlet_profiles.png", "diff_vy_pressure.png"]
SWEEP_PNGS = ["fig6_janssen.png", "fig7_mf_vs_stress.png", "fig8_beverloo.png", "fig9_vs_orifice.png",
              "fig10_velocity_scaling.png", "fig11_delta_v_scaling.png"]
TMP: Path
RUNS: dict[str, subprocess.CompletedProcess] = {}
REPORT_PROVENANCE = dict(syn.PROVENANCE, git_commit="fedcba9876543210fedcba9876543210fedcba98", git_dirty="true")


def pm_text(v: float, e: float) -> str:
    """value ± error as the report writes it (the value to the error's second significant digit)."""
    decimals = max(0, 1 - int(np.floor(np.log10(e))))
    return f"{v:.{decimals}f} ± {e:.{decimals}f}"


def png_width(path: Path) -> int:
    import matplotlib.image as mpimg

    return mpimg.imread(path).shape[1]


def run(script: str, *args) -> subprocess.CompletedProcess:
    env = dict(os.environ, MPLBACKEND="Agg", SILOFLOW_FIG_DPI="72",  # low resolution: faster
               SILOFLOW_PROVENANCE=json.dumps(REPORT_PROVENANCE))  # as siloflow passes it
    return subprocess.run([PYTHON, str(REPORT / script), *map(str, args)], capture_output=True, text=True,
                          env=env, timeout=120)


def setUpModule():
    global TMP
    TMP = Path(tempfile.mkdtemp(prefix="siloflow_report_test_"))
    syn.make_result_dir(TMP / "full", H=70.0)
    syn.make_result_dir(TMP / "full_calibrated", H=70.0)  # `siloflow calibrate` run on it
    syn.write_calibration(TMP / "full_calibrated")
    syn.make_result_dir(TMP / "dem_only", H=50.0, sides=("dem",), compare=False)
    syn.make_result_dir(TMP / "full_verdict", H=70.0)
    cmp = json.loads((TMP / "full_verdict" / "compare" / "summary.json").read_text())
    cmp["verdict"] = syn.verdict(first_name="full_verdict")
    (TMP / "full_verdict" / "compare" / "summary.json").write_text(json.dumps(cmp))
    syn.write_cells_csv(TMP / "full_verdict")
    syn.make_result_dir(TMP / "corrupt", H=50.0)
    for side in ("dem", "continuum"):
        (TMP / "corrupt" / side / "fields.h5").write_bytes(b"this is not an HDF5 file")
    syn.make_sweep_dir(TMP / "sweep")
    syn.make_sweep_dir(TMP / "sweep_calibrated", calibrated=True)
    syn.make_sweep_dir(TMP / "sweep_continuum_only", dem=False)
    syn.make_sweep_dir(TMP / "janssen_only", points=[(14.0, 50.0), (14.0, 100.0), (14.0, 150.0)])
    syn.make_varied_sweep_dir(TMP / "sweep_varied")
    (TMP / "sweep_varied" / "figures").mkdir()
    (TMP / "sweep_varied" / "figures" / "groups_grains.polydispersity.png").write_bytes(b"stale")  # no longer varied
    (TMP / "empty").mkdir()
    jobs = {
        "report_sweep": ("report.py", TMP / "sweep"),
        "report_sweep_calibrated": ("report.py", TMP / "sweep_calibrated"),
        "report_sweep_continuum_only": ("report.py", TMP / "sweep_continuum_only"),
        "report_sweep_varied": ("report.py", TMP / "sweep_varied"),
        "figures_full": ("figures.py", TMP / "full", "--out", TMP / "figs_out"),
        "sweep_figures": ("sweep_figures.py", TMP / "janssen_only", "--out", TMP / "sweep_figs_out"),
        "report_full": ("report.py", TMP / "full"),
        "report_full_calibrated": ("report.py", TMP / "full_calibrated"),
        "report_full_verdict": ("report.py", TMP / "full_verdict"),
        "report_dem_only": ("report.py", TMP / "dem_only"),
        "report_corrupt": ("report.py", TMP / "corrupt"),
    }
    for script, name in (("figures.py", "empty"), ("sweep_figures.py", "does_not_exist"), ("report.py", "empty")):
        jobs[f"{script}:{name}"] = (script, TMP / name)
    # The scripts are independent (distinct output folders): run them side by side.
    with ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 2)) as pool:
        futures = {key: pool.submit(run, *args) for key, args in jobs.items()}
        for key, f in futures.items():
            RUNS[key] = f.result()


def tearDownModule():
    if os.environ.get("SILOFLOW_KEEP_TEST_OUTPUT"):
        print(f"test output kept in {TMP}", file=sys.stderr)
    else:
        shutil.rmtree(TMP, ignore_errors=True)


class Checks(unittest.TestCase):
    maxDiff = 2000

    def assertIn(self, member, container, msg=None):  # noqa: N802 - do not print whole reports
        if member not in container:
            self.fail(f"{member!r} not found" + (f": {msg}" if msg else ""))

    def assertNotIn(self, member, container, msg=None):  # noqa: N802
        if member in container:
            self.fail(f"{member!r} unexpectedly found" + (f": {msg}" if msg else ""))
    def ok(self, key):
        r = RUNS[key]
        self.assertEqual(r.returncode, 0, f"{key} failed:\n{r.stdout}\n{r.stderr}")
        return r

    def assert_png(self, path: Path):
        import matplotlib.image as mpimg

        self.assertTrue(path.is_file(), f"missing figure {path}")
        self.assertGreater(path.stat().st_size, 8_000, f"{path} is suspiciously small")
        self.assertEqual(path.read_bytes()[:8], b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG")
        img = mpimg.imread(path)
        self.assertGreater(img.shape[0], 250, f"{path}: height {img.shape[0]}")
        self.assertGreater(img.shape[1], 350, f"{path}: width {img.shape[1]}")
        rgb = (img[..., :3] * 255).astype(np.uint8).reshape(-1, 3)
        colours = np.unique(rgb[:: max(1, len(rgb) // 200_000)], axis=0)
        self.assertGreater(len(colours), 40, f"{path} has only {len(colours)} colours: blank?")
        self.assertGreater(float(img[..., :3].std()), 0.03, f"{path} looks blank")

    def html(self, d: Path) -> str:
        p = d / "report.html"
        self.assertTrue(p.is_file(), f"no {p}")
        return p.read_text(encoding="utf-8")

    def assert_embeds(self, html: str, pngs: list[Path]):
        blobs = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', html)
        decoded = {base64.b64decode(b) for b in blobs}
        for p in pngs:
            self.assertIn(p.read_bytes(), decoded, f"report does not embed {p.name}")

    def assert_self_contained(self, html: str):
        self.assertNotRegex(html, r'(src|href)="(https?:|//|file:)', "external asset referenced")
        self.assertNotIn("<link", html)
        self.assertNotIn("<script", html)
        self.assertIn("<style>", html)

    def assert_no_temporaries(self, d: Path):
        left = [p for p in d.rglob("*") if p.name.endswith(".tmp")]
        self.assertEqual(left, [], "temporary files left behind")

    # ---- single result ---------------------------------------------------------------------------

    def test_figures_script_writes_every_png(self):
        self.ok("figures_full")
        for name in SINGLE_PNGS:
            self.assert_png(TMP / "figs_out" / name)
        self.assert_no_temporaries(TMP / "figs_out")

    def test_full_report(self):
        self.ok("report_full")
        d = TMP / "full"
        for name in SINGLE_PNGS:
            self.assert_png(d / "figures" / name)
        html = self.html(d)
        self.assert_self_contained(html)
        self.assert_embeds(html, [d / "figures" / n for n in SINGLE_PNGS])
        for title in ("Fig. 2", "Fig. 3", "Fig. 4", "Fig. 5", "continuum minus DEM"):
            self.assertIn(title, html)
        # numbers table: every compared quantity with DEM +- err, continuum, ratio and agree
        dem = syn.point_numbers(40.0, 14.0, 70.0, "dem")
        con = syn.point_numbers(40.0, 14.0, 70.0, "continuum")
        for q in ("mass_flow_rate", "y_t_axis", "sigma_yy_base_mean", "sigma_yy_at_y_t_axis"):
            row = re.search(rf"<tr><td class=\"l\">{q}</td>.*?</tr>", html)
            self.assertIsNotNone(row, f"no table row for {q}")
            row = row.group(0)
            v, e = dem[q], 0.02 * dem[q]
            decimals = max(0, 1 - int(np.floor(np.log10(e))))
            self.assertIn(f"{v:.{decimals}f} ± {e:.{decimals}f}", row, f"{q}: DEM value ± error")
            self.assertIn(f"{con[q]:.4g}", row, f"{q}: continuum value")
            self.assertIn(f"{con[q] / dem[q]:.3g}", row, f"{q}: ratio")
            self.assertRegex(row, r'<td class="(yes|no)">(yes|no)</td>', f"{q}: agree")
        self.assertIn("ratio cont/DEM", html)
        # the outlet: the figure, and the decomposition table as compare/summary.json has it
        self.assertIn("Outlet profiles", html)
        out = syn.outlet_comparison(40.0, 14.0, 70.0)
        sec = html[html.index("Outlet flux decomposition</h2>"):html.index("<h2>Runs")]
        self.assertRegex(sec, r'<tr><td class="l">phi_flux_weighted</td>')
        self.assertNotIn('<td class="l">outlet / flux</td>', html)  # not among the compared numbers
        for k in ("flux_ratio", "density_factor", "velocity_factor"):
            self.assertIn(pm_text(out["decomposition"][k]["value"], out["decomposition"][k]["stderr"]), sec, k)
        # the continuum's model and every one of its parameters, not mu_s, mu_2, I0 alone
        for k, v in syn.CONTINUUM_RHEOLOGY.items():
            self.assertIn(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}", html, k)
        self.assertIn("Continuum rheology: model = mu_of_I", html)
        self.assertIn("critical_gradient = 0.01", html, "case.toml text")
        self.assertIn("Nothing is missing", html)
        # a continuum solve accepted in a limit cycle says so, with its band of Q; the DEM has none
        self.assertRegex(html, r'<tr><td class="l">accepted in a limit cycle: band of Q</td><td>n/a</td>'
                               r'<td>0\.00028</td></tr>')
        # provenance: the code that made each summary, and the one that drew the report
        prov = html[html.index("Provenance</h2>"):]
        self.assertIn(syn.PROVENANCE["git_commit"], prov)
        self.assertIn("synthetic-host", prov)
        self.assertRegex(prov, r"this report</td>.*?fedcba9876543210fedcba9876543210fedcba98.*?true")
        self.assert_no_temporaries(d)

    def test_missing_continuum_is_reported_not_fatal(self):
        r = self.ok("report_dem_only")
        d = TMP / "dem_only"
        for name in SINGLE_PNGS[:-1]:
            self.assert_png(d / "figures" / name)
        self.assertFalse((d / "figures" / "diff_vy_pressure.png").exists())
        html = self.html(d)
        self.assert_embeds(html, [d / "figures" / n for n in SINGLE_PNGS[:-1]])
        self.assertIn("continuum: MISSING", html)
        self.assertIn("continuum results are missing", html)
        self.assertIn("Difference maps (continuum minus DEM) not drawn", html)
        self.assertIn("compare/summary.json is missing", html)
        self.assertIn("no agreement test was made", html)
        self.assertIn("mass_flow_rate", html)
        self.assertNotIn("Traceback", r.stderr)

    def test_unreadable_fields_are_reported(self):
        r = self.ok("report_corrupt")
        html = self.html(TMP / "corrupt")
        for side in ("dem", "continuum"):
            self.assertIn(f"{side}/fields.h5 could not be read", html)
        self.assertIn("Fig. 2 (velocity) not drawn", html)
        self.assertIn("mass_flow_rate", html)  # the numbers table still comes from compare/summary.json
        self.assertNotIn("Traceback", r.stderr)

    def test_not_a_result_dir_exits_2(self):
        for key in [k for k in RUNS if ":" in k]:
            script, name = key.split(":")
            path, r = TMP / name, RUNS[key]
            self.assertEqual(r.returncode, 2, f"{script} {path}: rc {r.returncode}\n{r.stderr}")
            self.assertIn(str(path), r.stderr, f"{script}: the message should name the path")
            self.assertNotIn("Traceback", r.stderr)
        self.assertFalse((TMP / "empty" / "report.html").exists())

    # ---- sweep -----------------------------------------------------------------------------------

    def test_sweep_figures_script(self):
        # A fill-height sweep only: the Janssen figures are drawn, the orifice figures named as not drawn.
        r = self.ok("sweep_figures")
        for name in SWEEP_PNGS[:2]:
            self.assert_png(TMP / "sweep_figs_out" / name)
        for name in SWEEP_PNGS[2:]:
            self.assertFalse((TMP / "sweep_figs_out" / name).exists(), name)
        for fig in ("Fig. 8", "Fig. 9", "Fig. 10", "Fig. 11"):
            self.assertIn(f"note: {fig}", r.stdout)
        self.assert_no_temporaries(TMP / "sweep_figs_out")

    def test_sweep_report(self):
        self.ok("report_sweep")
        d = TMP / "sweep"
        html = self.html(d)
        self.assert_self_contained(html)
        for name in SWEEP_PNGS:
            self.assert_png(d / "figures" / name)
        self.assert_embeds(html, [d / "figures" / n for n in SWEEP_PNGS])
        rep = d / "points" / "D14_H150"  # the point nearest to D = 14, H = 250
        self.assert_embeds(html, [rep / "figures" / n for n in SINGLE_PNGS])
        for q in ("C_prime", "K_base", "K_transition"):
            self.assertRegex(html, rf"<td class=\"l\">{q}</td>", f"sweep compared quantity {q}")
        self.assertIn("0.570 ± 0.010", html, "Janssen K at the base from fits.json")
        self.assertIn("0.620 ± 0.020", html, "Janssen K at the transition point from fits.json")
        self.assertIn("Beverloo", html)
        for D, H in ((10, 100), (12, 100), (14, 50), (14, 100), (14, 150)):
            self.assertIn(f"points/D{D}_H{H}", html, f"points table row D = {D}, H = {H}")
        self.assert_no_temporaries(d)

    def test_varied_sweep_reports_every_group(self):
        # [sweep.vary]: a table per group with its compared numbers and fits as siloflow wrote them,
        # one figure per varied key, the paper's figures of the first group, the varied values in
        # the points table; a group figure of a key no longer varied is removed.
        self.ok("report_sweep_varied")
        d = TMP / "sweep_varied"
        html = self.html(d)
        self.assert_self_contained(html)
        self.assertIn("Fits per group", html)
        for a, b in syn.VARIED_COMBOS:
            self.assertIn(f"<h3>contact.tangential_damping_ratio = {a:g}, contact.wall_tangential_damping_ratio = {b:g}</h3>",
                          html)
        for g in range(len(syn.VARIED_COMBOS)):  # each group's own C' in its table
            self.assertIn(pm_text(syn.varied_c_prime(g), 0.02), html, f"group {g} C'")
        self.assertIn(pm_text(27.0, 0.5), html, "the last group's y_t0")
        groups = [d / "figures" / f"groups_{k}.png" for k in syn.VARIED_KEYS]
        for f in groups:
            self.assert_png(f)
        self.assert_embeds(html, groups)
        self.assertFalse((d / "figures" / "groups_grains.polydispersity.png").exists(), "stale group figure")
        self.assert_png(d / "figures" / "fig6_janssen.png")
        self.assertIn("figures below are those of the first group", html)
        self.assertIn("points/H100_D12_tangential_damping_ratio_3_wall_tangential_damping_ratio_10", html)
        self.assertRegex(html, r"<th[^>]*>contact.wall_tangential_damping_ratio</th>", "points table varied column")
        self.assert_no_temporaries(d)

    def test_verdict_is_shown_ranked_with_its_figure(self):
        # The verdict siloflow wrote: the ranking in its order, the goal cells, every point of every
        # run, and the m_f figure drawn from it; the result without a verdict shows none.
        self.ok("report_full_verdict")
        html = self.html(TMP / "full_verdict")
        self.assertIn("Verdict: which model reproduces the DEM", html)
        first = html.index("nonlocal (discharge-calibrated)")
        self.assertLess(first, html.index("nonlocal (case parameters)"), "ranked order")
        self.assertIn("synthetic goal", html)
        self.assertIn("Every point of every run", html)
        # The cell calibration beside the discharge calibration, with siloflow's z.
        self.assertIn("synthetic consistency criterion", html)
        m = re.search(r"<td[^>]*>rheology\.mu_2</td><td>0\.700 ± 0\.030</td><td>1\.000 ± 0\.040</td><td>6</td>", html)
        self.assertIsNotNone(m, "the consistency row of mu_2")
        self.assertTrue((TMP / "full_verdict" / "figures" / "verdict_mass_flow_rate.png").exists())
        # The model curves over the DEM's cells (the calibration's cells.csv) and the fluidity
        # fields side by side, embedded; what is missing is said under them.
        figs = [TMP / "full_verdict" / "figures" / n for n in ("verdict_mu_phi_of_I.png", "verdict_fluidity.png")]
        for f in figs:
            self.assert_png(f)
        self.assert_embeds(html, figs)
        self.assertIn("Model friction mu(I) and packing fraction Phi(I) over the DEM&#x27;s cells", html)
        self.assertIn("calibration/nonlocal/cells/cells.csv", html)
        self.assertIn("nonlocal (discharge-calibrated): no model curves (synthetic refusal of the model)", html)
        self.assertIn("Granular fluidity g: DEM and continuum runs (point full_verdict)", html)
        self.assertIn("nonlocal (discharge-calibrated): no fields (a calibration&#x27;s solves are cached", html)
        self.assertNotIn("has no &#x27;gammadot_over_mu&#x27; field", html)
        self.assertNotIn("Verdict", self.html(TMP / "full"))
        # The verdict is not a compared quantity of the top-level table.
        self.assertNotIn("verdict /", html)

    def test_continuum_only_sweep_reports_no_missing_dem(self):
        # sweep.dem = false: no DEM by design, so no DEM columns, no "DEM ... missing" note, and the
        # report says what kind of sweep it is.
        self.ok("report_sweep_continuum_only")
        html = self.html(TMP / "sweep_continuum_only")
        self.assertIn("Continuum-only sweep", html)
        self.assertNotIn("DEM results missing", html)
        self.assertNotIn("m_f DEM", html.replace("<br>", " "), "points table DEM column")
        self.assertIn("points/D14_H100", html)

    def test_sweep_without_calibration_has_no_calibrated_parts(self):
        self.ok("report_sweep")
        d = TMP / "sweep"
        html = self.html(d)
        self.assertNotIn("calibrat", html.lower(), "a sweep without --calibrated mentions a calibration")
        self.assertNotIn("continuum_calibrated", html)
        self.assertNotIn(" cal.</th>", html, "points table columns of the calibrated side")
        self.assertIn("Nothing is missing", html)
        self.assertLess(png_width(d / "figures" / "fig6_janssen.png"),
                        0.85 * png_width(TMP / "sweep_calibrated" / "figures" / "fig6_janssen.png"),
                        "Fig. 6 of a sweep without the calibrated side should keep three panels")

    def test_calibrated_sweep_report(self):
        r = self.ok("report_sweep_calibrated")
        self.assertNotIn("Traceback", r.stderr)
        d = TMP / "sweep_calibrated"
        html = self.html(d)
        self.assert_self_contained(html)
        for name in SWEEP_PNGS:
            self.assert_png(d / "figures" / name)
        self.assert_embeds(html, [d / "figures" / n for n in SWEEP_PNGS])
        rep = d / "points" / "D14_H150"
        self.assert_embeds(html, [rep / "figures" / n for n in SINGLE_PNGS])
        self.assertIn("Nothing is missing", html)
        # the calibrated comparison: its own table, the calibrated continuum's value, ratio and agree
        m = re.search(r"<h2>Compared numbers \(sweep\): DEM against the continuum with the DEM-calibrated "
                      r"mu\(I\)</h2>(.*?)<h2>", html, re.S)
        self.assertIsNotNone(m, "no calibrated compared-numbers section")
        cal = m.group(1)
        for q, (v, e, agree) in syn.CAL_COMPARED.items():
            row = re.search(rf"<tr><td class=\"l\">{q}</td>.*?</tr>", cal)
            self.assertIsNotNone(row, f"calibrated table: no row for {q}")
            self.assertIn(pm_text(v, e), row.group(0), f"{q}: calibrated continuum value ± error")
            self.assertIn('<td class="yes">yes</td>' if agree else '<td class="no">no</td>', row.group(0))
        self.assertIn("ratio cal./DEM", cal)
        self.assertIn("K_base_by_orifice / D=14.0", cal, "nested calibrated quantities")
        # ... and the literature table keeps the literature continuum, without calibrated rows
        lit = re.search(r"<h2>Compared numbers \(sweep\)</h2>(.*?)<h2>", html, re.S).group(1)
        self.assertIn("1.530 ± 0.030", lit)
        self.assertNotIn("calibrated", lit)
        # the calibration: parameters with errors, I range, cells, chi2/dof
        m = re.search(r"<h2>mu\(I\) calibration</h2>(.*?)<h2>", html, re.S)
        self.assertIsNotNone(m, "no calibration section")
        sec = m.group(1)
        c = syn.CALIBRATION
        for k in ("mu_s", "mu_2", "I0"):
            self.assertRegex(sec, rf"<td class=\"l\">{k}</td><td>{syn.LITERATURE[k]:.4g}</td>"
                                  rf"<td>{re.escape(pm_text(*c[k]))}</td>", f"calibration {k}")
        self.assertIn(f"{c['I_range'][0]:.3g} .. {c['I_range'][1]:.3g}", sec)
        self.assertIn(f"{c['cells_used']} of {c['cells_total']}", sec)
        self.assertIn(f"{c['chi2'] / c['dof']:.3g} (chi2", sec)
        # the calibrated side in the fits, the points table and the figure captions
        self.assertRegex(html, r'<td class="l">continuum_calibrated</td><td>14</td><td>0.580 ± 0.010</td>')
        self.assertIn("m_f cal.</th>", html)
        cal_mf = syn.point_numbers(40.0, 10.0, 100.0, syn.CAL)["mass_flow_rate"]
        self.assertIn(f"<td>{cal_mf:.4g}</td>", html, "points table: calibrated m_f")
        self.assertIn("continuum_calibrated/; its fits from compare/fits.json", html, "sweep figure captions")
        self.assertIn("continuum (DEM-calibrated mu(I)): summary + fields", html, "representative point status")
        self.assertIn("Second row: the continuum with the DEM-calibrated mu(I) minus DEM", html)
        # the figure of the calibration cells, inside the calibration section
        self.assert_png(d / "figures" / "fig_mu_of_I.png")
        self.assert_embeds(html, [d / "figures" / "fig_mu_of_I.png"])
        self.assertIn('id="fig_mu_of_I"', sec)
        self.assertIn("coloured by the 2 points pooled", sec)
        self.assert_no_temporaries(d)

    def test_result_with_calibration_shows_it(self):
        """A result directory after `siloflow calibrate`: the calibration section (the fit beside
        the case's [rheology]) and the figure of the cells; without calibration/, neither."""
        self.ok("report_full_calibrated")
        d = TMP / "full_calibrated"
        html = self.html(d)
        self.assert_self_contained(html)
        m = re.search(r"<h2>mu\(I\) calibration</h2>(.*?)<h2>", html, re.S)
        self.assertIsNotNone(m, "no calibration section")
        sec = m.group(1)
        self.assertIn(pm_text(*syn.CALIBRATION["mu_s"]), sec)
        self.assertIn("continuum mu(I) (the case&#x27;s [rheology])", sec)
        self.assert_png(d / "figures" / "fig_mu_of_I.png")
        self.assert_embeds(html, [d / "figures" / "fig_mu_of_I.png"])
        self.ok("report_full")
        self.assertNotIn("mu(I) calibration", self.html(TMP / "full"))
        self.assertFalse((TMP / "full" / "figures" / "fig_mu_of_I.png").exists())

    def test_calibrated_side_is_optional(self):
        from report import calibration_section
        from siloflow_io import CALIBRATED, is_result_dir, load_result, load_sweep

        # a result needs no continuum_calibrated/ ...
        self.assertTrue(is_result_dir(TMP / "full"))
        self.assertNotIn(CALIBRATED, load_result(TMP / "full", with_fields=False).sides)
        self.assertFalse(load_sweep(TMP / "sweep", with_fields=False).calibrated)
        # ... nor does continuum_calibrated/ alone make a result directory
        only = TMP / "calibrated_only"
        shutil.copytree(TMP / "sweep_calibrated" / "points" / "D14_H50" / CALIBRATED, only / CALIBRATED)
        self.assertFalse(is_result_dir(only))
        # a calibrated sweep without calibration.json: the section says so, and so do the notes
        sw = load_sweep(TMP / "sweep_calibrated", with_fields=False)
        self.assertTrue(sw.calibrated)
        self.assertIsNotNone(sw.calibration)
        sw.calibration = None
        notes: list[str] = []
        text = "".join(calibration_section(sw, notes, TMP / "section_figs"))
        self.assertIn("calibration.json is missing", text)
        self.assertTrue(any("calibration.json is missing" in n for n in notes), notes)
        # a calibrated continuum that ran with other parameters than calibration.json is named
        sw = load_sweep(TMP / "sweep_calibrated", with_fields=False)
        sw.points[0].result.sides[CALIBRATED].summary["rheology"]["mu_s"] = 0.5
        notes = []
        calibration_section(sw, notes, TMP / "section_figs")  # not over the report's own figures
        self.assertEqual(len(notes), 1, notes)
        self.assertIn("not those of calibration/calibration.json", notes[0])

    # ---- the report's own analysis ------------------------------------------------------------------

    def test_transition_is_read_not_recomputed(self):
        # y_t(x) has one rule, compare/fields/transition_point.hpp: the report draws the table the
        # C++ side wrote and says what to run when a file lacks it, instead of recomputing it.
        import fieldtools
        from siloflow_io import load_result

        res = load_result(TMP / "full")
        dem_table, dem_src = fieldtools.transition_profile(res.dem)
        self.assertIn("/profiles/transition", dem_src)
        self.assertEqual(len(dem_table["x"]), 14)
        res.continuum.fields.profiles.pop("transition")
        table, why = fieldtools.transition_profile(res.continuum)
        self.assertIsNone(table)
        self.assertIn("siloflow reanalyse", why)


if __name__ == "__main__":
    unittest.main(verbosity=2)
