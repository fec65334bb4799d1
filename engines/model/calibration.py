"""data/calibration.json: the lattice constants measured by the project, read and written here only.

Two sections, each with its own producer:

- ``hcp``: the 3D modulus factor C (E = C kn / a) and the lattice Poisson ratios for a
  (shear_ratio, alpha_kr) pair, from static linear solves of HCP blocks
  (yade_scripts/studies/calibrate.py, ``make calibrate``);
- ``creep``: the creep lattice constant c = A_measured / A_raw per dimension, from a
  raw-mode Glen's-law sweep (analysis/glen_fit.py ``calibrate=1``, ``make calibrate-creep``).

Writing one section keeps the other.  The file is replaced atomically.

A third table lives in its own file, data/porosity_modulus.json, so that regenerating it does not make every run
that reads data/calibration.json stale: the Young's modulus of the lattice with a fraction of its bonds broken at
start (``porosity``), as a fraction of the intact lattice's, per dimension, from static linear solves of
blocks over several seeds (yade_scripts/studies/calibrate.py ``part=porosity``, ``make calibrate-porosity``).
A fourth, data/creep_porosity.json, holds the creep constant c of porous lattices, per dimension and melt energy,
from raw-mode Glen sweeps under the calving scene's full model (yade_scripts/studies/creep_porosity.py,
``make calibrate-creep-porous``).
"""
import json
import os

import numpy as np

PATH = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "data", "calibration.json")
SECTIONS = ("hcp", "creep")
POROSITY_PATH = os.path.join(os.path.dirname(PATH), "porosity_modulus.json")
CREEP_POROSITY_PATH = os.path.join(os.path.dirname(PATH), "creep_porosity.json")
# porosities up to this take the intact lattice's creep constant (choice: porosity 0.1 moves the 2D c by -2 % with
# the full melt energy and -11 % with the deviatoric one, data/creep_porosity.json against data/calibration.json,
# so 0.01, the slope scene's, moves it by about 1 %, inside the intact constant's own spread of 4-6 % over the
# sweep's stresses)
CREEP_POROSITY_INTACT = 0.01


def load(path=PATH):
    """The whole file as a dict ({} if it does not exist)."""
    try:
        with open(path) as f:
            return json.load(f)
    except FileNotFoundError:
        return {}


def update(section, value, note=None, path=PATH):
    """Replace one section (``hcp`` or ``creep``), keeping the rest of the file."""
    if section not in SECTIONS:
        raise KeyError(f"calibration section {section!r} is not one of {SECTIONS}")
    cal = load(path)
    cal[section] = value
    if note is not None:
        cal.setdefault("notes", {})[section] = note
    _write(cal, path)


def _write(value, path):
    """Write ``value`` as JSON to ``path`` atomically (a temporary file, then a rename)."""
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(value, f, indent=1)
        f.write("\n")
    os.replace(tmp, path)


def hcp_entry(shear_ratio, alpha_kr, path=PATH):
    """The stored 3D modulus entry for this (shear_ratio, alpha_kr), or None."""
    for entry in load(path).get("hcp", []):
        if abs(entry["shear_ratio"] - shear_ratio) < 1e-9 and abs(entry["alpha_kr"] - alpha_kr) < 1e-9:
            return entry
    return None


def creep_key(dim, energy="full"):
    """The creep section's key of a dimension and melt energy: 2d, 3d, 2d_deviatoric, 3d_deviatoric."""
    return f"{dim}d" if energy == "full" else f"{dim}d_{energy}"


def creep_constant(dim, energy="full", porosity=0.0, path=PATH, porous_path=CREEP_POROSITY_PATH):
    """The creep lattice constant c = A_measured / A_raw for the dimension, melt energy (``melt_energy``) and
    porosity, or None where it was not measured: the intact lattice's up to CREEP_POROSITY_INTACT, beyond that
    only a porosity measured in data/creep_porosity.json (no value is interpolated or carried over)."""
    if not creep_porous(porosity):
        entry = load(path).get("creep", {}).get(creep_key(dim, energy))
    else:
        rows = load(porous_path).get(creep_key(dim, energy), {}).get("rows", [])
        entry = next((r for r in rows if _same_porosity(r["porosity"], porosity)), None)
    return None if entry is None else entry["c"]


def creep_porous(porosity):
    """Whether a lattice of this porosity needs its own creep constant (data/creep_porosity.json) rather than the
    intact lattice's (data/calibration.json)."""
    return porosity > CREEP_POROSITY_INTACT


def _same_porosity(p, q):
    return abs(p - q) < 1e-9


def update_creep_porosity(key, row, note, path=CREEP_POROSITY_PATH):
    """Put ``row`` (a dict with ``porosity`` and ``c``) into data/creep_porosity.json under ``key``, replacing a row
    of the same porosity (atomically)."""
    d = load(path)
    d["note"] = note
    rows = [r for r in d.get(key, {}).get("rows", []) if not _same_porosity(r["porosity"], row["porosity"])]
    d[key] = {"rows": sorted(rows + [row], key=lambda r: r["porosity"])}
    _write(d, path)


def write_porosity(value, path=POROSITY_PATH):
    """Replace data/porosity_modulus.json (atomically)."""
    _write(value, path)


def porosity_factor(dim, porosity, path=POROSITY_PATH):
    """E(porosity) / E(intact lattice) of a dimension, linear between the measured porosities (1 at 0), or None
    beyond the largest one measured or without the file."""
    if porosity <= 0:
        return 1.0
    try:
        with open(path) as f:
            rows = json.load(f)[f"{dim}d"]["rows"]
    except (FileNotFoundError, KeyError):
        return None
    ps = [0.0] + [r["porosity"] for r in rows]
    if porosity > ps[-1]:
        return None
    return float(np.interp(porosity, ps, [1.0] + [r["E_ratio"] for r in rows]))
