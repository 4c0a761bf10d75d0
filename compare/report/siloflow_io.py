"""Reading siloflow result directories (no plotting here).

One place for everything the figure and report scripts read: the fields files written by
compare/fields/field_io.cpp, the summaries, the case as run, sweep listings and fits. Nothing here
raises for a missing or unreadable part of a result; it is recorded in the `notes` of the object
that would have held it, so figures and the report can say what is missing.

Layout of a fields file (docs/outputs.md):
  /                        attribute metadata_json (the case as run, summary numbers)
  /grid                    attributes nx, ny, x0, y0, dx, dy; datasets x [nx], y [ny] (cell centres)
  /fields/<name>           [ny][nx], attributes unit, description; NaN where undefined
  /fields/<name>_stderr    standard errors, marked by the attribute stderr_of = <name>
  /profiles/<table>/<col>  1D columns, attribute unit
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

SIDES = ("dem", "continuum")  # always loaded; a missing one is reported as missing
# The continuum solved with the mu(I) calibrated from the DEM fields (`siloflow sweep --calibrated`):
# loaded only where its directory exists, so results without it read (and render) as before.
CALIBRATED = "continuum_calibrated"
OPTIONAL_SIDES = (CALIBRATED,)
ALL_SIDES = SIDES + OPTIONAL_SIDES
SIDE_LABEL = {"dem": "DEM", "continuum": "continuum", CALIBRATED: "continuum (DEM-calibrated mu(I))"}
# For legends and table headers, where the full label does not fit.
SIDE_SHORT = {"dem": "DEM", "continuum": "continuum", CALIBRATED: "calibrated continuum"}
# Keys of a compare/summary.json that are not compared quantities of its top level: the
# calibrated comparison (a whole comparison of its own), the rheology note and the outlet
# integrals with their flux decomposition (a table of their own, report.outlet_table), and the
# verdict over every model run (report.verdict_section).
NOT_COMPARED = ("calibrated", "rheology", "outlet", "verdict")
COMPARED = ("mass_flow_rate", "y_t_axis", "sigma_yy_base_mean", "sigma_yy_at_y_t_axis")
SWEEP_COMPARED = ("C_prime", "k", "K_base", "K_transition")


class NotAResultDir(Exception):
    """The path given is not a result (or sweep) directory; the message names it."""


# ---- small helpers ------------------------------------------------------------------------------

def num(value: Any) -> float:
    """A float from a json number, null or string; NaN when there is none."""
    if value is None or isinstance(value, bool):
        return math.nan
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def finite(value: Any) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value)


def value_err(obj: Any, *names: str) -> tuple[float, float]:
    """(value, stderr) of the first of `names` found in `obj`.

    Accepts {"name": v, "name_stderr": e}, {"name": {"value": v, "stderr": e}} and
    {"name": v} (stderr NaN)."""
    if not isinstance(obj, dict):
        return math.nan, math.nan
    for name in names:
        if name not in obj:
            continue
        v = obj[name]
        if isinstance(v, dict):
            return num(v.get("value")), num(v.get("stderr", v.get("error")))
        return num(v), num(obj.get(name + "_stderr", obj.get(name + "_error")))
    return math.nan, math.nan


def read_json(path: Path, notes: list[str]) -> dict | None:
    if not path.is_file():
        notes.append(f"{path} is missing")
        return None
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, ValueError) as e:
        notes.append(f"{path} could not be read: {e}")
        return None
    if not isinstance(data, (dict, list)):
        notes.append(f"{path} holds no json object")
        return None
    return data


def write_atomically(path: Path, data: bytes) -> None:
    """Writes `data` to a temporary file beside `path`, then renames it over `path`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix="." + path.name + ".", suffix=".tmp")
    try:
        mask = os.umask(0)
        os.umask(mask)
        os.fchmod(fd, 0o666 & ~mask)  # mkstemp makes 0600; give the file the usual permissions
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _text(value: Any) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray) and value.size == 1:
        return _text(value.item())
    return str(value)


# ---- fields files -------------------------------------------------------------------------------

@dataclass
class FieldFile:
    """The contents of one fields.h5: grid, fields [ny][nx], standard errors, profile tables."""

    path: Path
    nx: int
    ny: int
    x0: float
    y0: float
    dx: float
    dy: float
    x: np.ndarray  # cell centres [nx]
    y: np.ndarray  # cell centres [ny]
    fields: dict[str, np.ndarray] = field(default_factory=dict)
    stderr: dict[str, np.ndarray] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)
    descriptions: dict[str, str] = field(default_factory=dict)
    profiles: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    profile_units: dict[str, dict[str, str]] = field(default_factory=dict)
    metadata: dict = field(default_factory=dict)

    def get(self, name: str) -> np.ndarray | None:
        return self.fields.get(name)

    def err(self, name: str) -> np.ndarray | None:
        return self.stderr.get(name)

    def extent(self) -> tuple[float, float, float, float]:
        return (self.x0, self.x0 + self.nx * self.dx, self.y0, self.y0 + self.ny * self.dy)

    def same_grid(self, other: "FieldFile") -> bool:
        return (self.nx, self.ny) == (other.nx, other.ny) and np.allclose(
            [self.x0, self.y0, self.dx, self.dy], [other.x0, other.y0, other.dx, other.dy])


def read_fields(path: Path) -> FieldFile:
    """Reads a fields.h5; raises OSError/KeyError/ValueError with the path on a broken file."""
    import h5py  # only the scripts that read fields need it

    path = Path(path)
    with h5py.File(path, "r") as f:
        if "grid" not in f or "fields" not in f:
            raise ValueError(f"{path}: no /grid or /fields group (not a siloflow fields file)")
        g = f["grid"].attrs
        nx, ny = int(g["nx"]), int(g["ny"])
        x0, y0, dx, dy = (float(g[k]) for k in ("x0", "y0", "dx", "dy"))
        x = np.asarray(f["grid/x"][...], float) if "x" in f["grid"] else x0 + dx * (np.arange(nx) + 0.5)
        y = np.asarray(f["grid/y"][...], float) if "y" in f["grid"] else y0 + dy * (np.arange(ny) + 0.5)
        meta: dict = {}
        if "metadata_json" in f.attrs:
            try:
                meta = json.loads(_text(f.attrs["metadata_json"]))
            except ValueError:
                meta = {}
        ff = FieldFile(path, nx, ny, x0, y0, dx, dy, x, y, metadata=meta if isinstance(meta, dict) else {})
        pending = []
        for name, ds in f["fields"].items():
            if not isinstance(ds, h5py.Dataset):
                continue
            data = np.asarray(ds[...], float)
            if data.shape != (ny, nx):
                raise ValueError(f"{path}: /fields/{name} has shape {data.shape}, the grid ({ny}, {nx})")
            if "stderr_of" in ds.attrs:
                pending.append((_text(ds.attrs["stderr_of"]), data))
                continue
            ff.fields[name] = data
            ff.units[name] = _text(ds.attrs.get("unit", ""))
            ff.descriptions[name] = _text(ds.attrs.get("description", ""))
        for of, data in pending:
            ff.stderr[of] = data
        if "profiles" in f:
            for tname, grp in f["profiles"].items():
                if not isinstance(grp, h5py.Group):
                    continue
                ff.profiles[tname] = {c: np.asarray(ds[...], float).ravel() for c, ds in grp.items()
                                      if isinstance(ds, h5py.Dataset)}
                ff.profile_units[tname] = {c: _text(ds.attrs.get("unit", "")) for c, ds in grp.items()
                                           if isinstance(ds, h5py.Dataset)}
    return ff


# ---- one result directory -----------------------------------------------------------------------

@dataclass
class Side:
    """One solver's outputs in a result directory; `present` is False when nothing could be read."""

    name: str
    summary: dict | None = None
    fields: FieldFile | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def label(self) -> str:
        return SIDE_LABEL.get(self.name, self.name)

    @property
    def present(self) -> bool:
        return self.summary is not None or self.fields is not None

    def number(self, key: str) -> tuple[float, float]:
        return value_err(self.summary or {}, key)


@dataclass
class Result:
    dir: Path
    case_text: str | None
    case: dict
    sides: dict[str, Side]
    compare: dict | None
    notes: list[str] = field(default_factory=list)

    @property
    def dem(self) -> Side:
        return self.sides["dem"]

    @property
    def continuum(self) -> Side:
        return self.sides["continuum"]

    def case_value(self, section: str, key: str, default: float = math.nan) -> float:
        v = num((self.case.get(section) or {}).get(key))
        return v if math.isfinite(v) else default

    @property
    def width(self) -> float:
        w = self.case_value("silo", "width")
        if not math.isfinite(w):
            ff = next((s.fields for s in self.sides.values() if s.fields is not None), None)
            w = ff.nx * ff.dx if ff is not None else math.nan
        return w

    @property
    def orifice(self) -> float:
        return self.case_value("silo", "orifice")

    @property
    def fill_height(self) -> float:
        return self.case_value("silo", "fill_height")

    @property
    def critical(self) -> float:
        return self.case_value("coarse_graining", "critical_gradient", 0.01)

    def field_sides(self) -> list[Side]:
        return [s for s in self.sides.values() if s.fields is not None]

    def side(self, name: str) -> Side:
        """The side `name`, an absent one (present False) when this result has none."""
        return self.sides.get(name) or Side(name)


def _parse_toml(text: str) -> dict:
    try:
        import tomllib
    except ImportError:  # Python < 3.11
        return {}
    try:
        return tomllib.loads(text)
    except Exception:  # noqa: BLE001 - an unparsable case file is reported as text only
        return {}


def is_result_dir(path: Path) -> bool:
    # Only the two base sides mark a result: a calibrated continuum is an addition, never required.
    path = Path(path)
    markers = ["case.toml"] + [f"{s}/{f}" for s in SIDES for f in ("summary.json", "fields.h5")]
    return path.is_dir() and any((path / m).exists() for m in markers)


def load_side(dirpath: Path, name: str, with_fields: bool = True) -> Side:
    side = Side(name)
    sdir = dirpath / name
    if not sdir.is_dir():
        side.notes.append(f"{side.label} results are missing (no {sdir})")
        return side
    side.summary = read_json(sdir / "summary.json", side.notes)
    if with_fields:
        fpath = sdir / "fields.h5"
        if not fpath.is_file():
            side.notes.append(f"{fpath} is missing")
        else:
            try:
                side.fields = read_fields(fpath)
            except Exception as e:  # noqa: BLE001 - any broken file becomes a note
                side.notes.append(f"{fpath} could not be read: {e}")
    return side


def load_result(dirpath: Path, with_fields: bool = True) -> Result:
    """Loads DIR; raises NotAResultDir when DIR holds none of the result files."""
    dirpath = Path(dirpath)
    if not is_result_dir(dirpath):
        raise NotAResultDir(f"{dirpath} is not a siloflow result directory "
                            "(no case.toml, dem/ or continuum/ results in it)")
    notes: list[str] = []
    case_text = None
    if (dirpath / "case.toml").is_file():
        case_text = (dirpath / "case.toml").read_text(encoding="utf-8", errors="replace")
    else:
        notes.append(f"{dirpath / 'case.toml'} is missing")
    sides = {s: load_side(dirpath, s, with_fields) for s in SIDES}
    for s in OPTIONAL_SIDES:
        if (dirpath / s).is_dir():
            sides[s] = load_side(dirpath, s, with_fields)
    compare = read_json(dirpath / "compare" / "summary.json", notes)
    # The case: from a summary (the case as run, as json), else the toml, else a fields file.
    case: dict = {}
    for s in sides.values():
        if s.summary and isinstance(s.summary.get("case"), dict):
            case = s.summary["case"]
            break
    if not case and case_text:
        case = _parse_toml(case_text)
    if not case:
        for s in sides.values():
            if s.fields is not None and isinstance(s.fields.metadata.get("case"), dict):
                case = s.fields.metadata["case"]
                break
    return Result(dirpath, case_text, case, sides, compare if isinstance(compare, dict) else None, notes)


# ---- sweeps -------------------------------------------------------------------------------------

@dataclass
class SweepPoint:
    orifice: float
    fill_height: float
    dir: Path
    result: Result | None
    note: str | None = None
    varied: dict = field(default_factory=dict)  # sweep.json's "varied": {case key: value}; {} unvaried


@dataclass
class Sweep:
    dir: Path
    points: list[SweepPoint]
    fits: dict | None
    compare: dict | None
    spec: dict
    notes: list[str] = field(default_factory=list)
    calibration: dict | None = None  # SWEEPDIR/calibration/calibration.json, when there is one

    @property
    def dem_run(self) -> bool:
        """False for a continuum-only sweep (sweep.dem = false, recorded in sweep.json)."""
        return bool(self.spec.get("dem", True)) if isinstance(self.spec, dict) else True

    @property
    def sides(self) -> list[str]:
        """The base sides (the DEM only if the sweep ran it), and an optional side where any point
        has it (in ALL_SIDES order)."""
        have = {n for p in self.points if p.result is not None for n in p.result.sides}
        base = [s for s in SIDES if s != "dem" or self.dem_run]
        return [s for s in ALL_SIDES if s in base or (s not in SIDES and s in have)]

    @property
    def calibrated(self) -> bool:
        return CALIBRATED in self.sides

    @property
    def varied_keys(self) -> list[str]:
        """The keys of [sweep.vary] in the sweep file's order (sweep.json "vary"); [] unvaried."""
        vary = self.spec.get("vary") if isinstance(self.spec, dict) else None
        return [a["key"] for a in vary if isinstance(a, dict) and isinstance(a.get("key"), str)] \
            if isinstance(vary, list) else []


def is_sweep_dir(path: Path) -> bool:
    return (Path(path) / "sweep.json").is_file()


def load_sweep(dirpath: Path, with_fields: bool = True) -> Sweep:
    dirpath = Path(dirpath)
    if not is_sweep_dir(dirpath):
        raise NotAResultDir(f"{dirpath} is not a siloflow sweep directory (no {dirpath / 'sweep.json'})")
    notes: list[str] = []
    spec = read_json(dirpath / "sweep.json", notes)
    if spec is None:
        raise NotAResultDir(f"{dirpath / 'sweep.json'} could not be read: " + "; ".join(notes))
    raw = spec if isinstance(spec, list) else spec.get("points", [])
    points = []
    for entry in raw if isinstance(raw, list) else []:
        if not isinstance(entry, dict) or "dir" not in entry:
            notes.append(f"sweep.json: point without a dir ignored: {entry!r}")
            continue
        pdir = Path(str(entry["dir"]))
        if not pdir.is_absolute():
            pdir = dirpath / pdir
        res, note = None, None
        try:
            res = load_result(pdir, with_fields)
        except NotAResultDir as e:
            note = str(e)
            notes.append(f"point D = {entry.get('orifice')}, H = {entry.get('fill_height')}: {e}")
        varied = entry.get("varied")
        points.append(SweepPoint(num(entry.get("orifice")), num(entry.get("fill_height")), pdir, res, note,
                                 varied if isinstance(varied, dict) else {}))
    if not points:
        notes.append(f"{dirpath / 'sweep.json'} lists no points")
    fits = read_json(dirpath / "compare" / "fits.json", notes)
    compare = read_json(dirpath / "compare" / "summary.json", notes)
    calibration = load_calibration(dirpath, notes)
    return Sweep(dirpath, points, fits if isinstance(fits, dict) else None,
                 compare if isinstance(compare, dict) else None,
                 spec if isinstance(spec, dict) else {"points": raw}, notes,
                 calibration if isinstance(calibration, dict) else None)


def load_calibration(dirpath: Path, notes: list[str]) -> dict | None:
    """DIR/calibration/calibration.json; its absence is no note (most results are not calibrated),
    an unreadable file is."""
    path = Path(dirpath) / "calibration" / "calibration.json"
    if not path.exists():
        return None
    data = read_json(path, notes)
    return data if isinstance(data, dict) else None


# ---- compared numbers ---------------------------------------------------------------------------

def compared_rows(compare: dict | None, prefix: str = "") -> list[dict]:
    """Flattens compare/summary.json into rows {name, dem, dem_err, continuum, continuum_err,
    ratio, agree}. A quantity is any object with a "dem" or "continuum" member; other objects are
    searched one level deeper (e.g. per fill height), their keys joined to the name. The keys of
    NOT_COMPARED are skipped (the calibrated comparison has its own table: compared_rows of it)."""
    rows: list[dict] = []
    if not isinstance(compare, dict):
        return rows
    for key, q in compare.items():
        if not isinstance(q, dict) or (not prefix and key in NOT_COMPARED):
            continue
        name = f"{prefix}{key}"
        if "dem" in q or "continuum" in q:
            dv, de = value_err(q, "dem")
            cv, ce = value_err(q, "continuum")
            agree = q.get("agree")
            rows.append({"name": name, "dem": dv, "dem_err": de, "continuum": cv, "continuum_err": ce,
                         "ratio": num(q.get("ratio")), "agree": agree if isinstance(agree, bool) else None})
        elif not prefix:
            rows.extend(compared_rows(q, prefix=f"{key} / "))
    return rows
