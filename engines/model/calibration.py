"""data/calibration.json: the lattice constants measured by the project, read and written here only.

Two sections, each with its own producer:

- ``hcp``: the 3D modulus factor C (E = C kn / a) and the lattice Poisson ratios for a
  (shear_ratio, alpha_kr) pair, from static linear solves of HCP blocks
  (yade_scripts/studies/calibrate.py, ``make calibrate``);
- ``creep``: the creep lattice constant c = A_measured / A_raw per dimension, from a
  raw-mode Glen's-law sweep (analysis/glen_fit.py ``calibrate=1``, ``make calibrate-creep``).

Writing one section keeps the other.  The file is replaced atomically.
"""
import json
import os

PATH = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "data", "calibration.json")
SECTIONS = ("hcp", "creep")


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
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(cal, f, indent=1)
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


def creep_constant(dim, energy="full", path=PATH):
    """The creep lattice constant c = A_measured / A_raw for the dimension and melt energy
    (``melt_energy``), or None."""
    entry = load(path).get("creep", {}).get(creep_key(dim, energy))
    return None if entry is None else entry["c"]
