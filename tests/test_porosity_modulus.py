"""The lattice's modulus against its porosity (data/porosity_modulus.json, make calibrate-porosity).

Physics from outside the code:
* the Voigt (affine) bound: a network with a fraction p of its bonds removed is at most (1 - p) as stiff,
  since the affine strain of the intact lattice is an admissible field whose energy falls by that fraction;
* the central-force effective-medium estimate for a diluted lattice of coordination z in d dimensions
  (Feng, Thorpe and Garboczi 1985: E / E0 = 1 - p / (1 - 2d/z), i.e. 1 - 3p for the triangular lattice, 1 - 2p for
  HCP) is a floor: the bonds' shear and bending springs only stiffen the network that central forces leave;
* the calibration is made by static linear solves; YADE's own dynamic relaxation (tension.py) of the same bonds
  must give the same modulus.
"""
import json
import os

import pytest

from conftest import ROOT
from engines.model import calibration

ROWS = json.load(open(os.path.join(ROOT, "data", "porosity_modulus.json")))
COORD = {2: 6, 3: 12}


@pytest.mark.parametrize("dim", [2, 3])
def test_measured_modulus_between_the_voigt_bound_and_central_force_emt(dim):
    rows = ROWS[f"{dim}d"]["rows"]
    assert len(rows) >= 4
    for r in rows:
        p, f = r["porosity"], r["E_ratio"]
        assert 1 - p / (1 - 2 * dim / COORD[dim]) < f < 1 - p, r
    ratios = [r["E_ratio"] for r in rows]
    assert ratios == sorted(ratios, reverse=True)


def test_factor_interpolates_and_refuses_beyond_the_table():
    rows = ROWS["2d"]["rows"]
    assert calibration.porosity_factor(2, 0.0) == 1.0
    assert calibration.porosity_factor(2, rows[0]["porosity"]) == pytest.approx(rows[0]["E_ratio"])
    mid = 0.5 * (rows[2]["porosity"] + rows[3]["porosity"])
    assert calibration.porosity_factor(2, mid) == pytest.approx(0.5 * (rows[2]["E_ratio"] + rows[3]["E_ratio"]))
    assert calibration.porosity_factor(2, rows[-1]["porosity"] + 0.01) is None


@pytest.mark.slow
def test_yade_static_tension_agrees_with_the_linear_solve(scene_runner):
    """A 40 m x 20 m bar at porosity 0.1 (seed 7): YADE's static tension, relaxed dynamically, against the linear
    static solve of the same bonds (material.measure_porosity_modulus); E raised by the table's factor, so the
    manifest's assembly modulus is 1e9 Pa."""
    from engines.model import material
    f = calibration.porosity_factor(2, 0.1)
    E = 1e9 / f
    r = scene_runner("tension", "snapshots=[0]", "Lx=40", "Lz=20", "t_end=2", "seed=7", "porosity=0.1", f"E={E:.6g}")
    assert r.rc == 0, r.stderr[-2000:]
    ratio, _ = material.measure_porosity_modulus((40.0, 1.0, 20.0), 1.0, 2, 0.1, 7, 1.0 / 13.0, 2.0)
    assert r.summary["E_measured_Pa"] == pytest.approx(E * ratio, rel=0.03)
    assert r.manifest["info"]["E_assembly_Pa"] == pytest.approx(1e9, rel=1e-3)


def test_creep_constant_of_a_porosity_is_measured_or_refused(tmp_path, scene_runner):
    cal, porous = tmp_path / "calibration.json", tmp_path / "creep_porosity.json"
    cal.write_text(json.dumps({"creep": {"2d": {"c": 4.0, "source": "t"}}}))
    calibration.update_creep_porosity("2d", {"porosity": 0.1, "c": 3.5}, "t", path=str(porous))
    calibration.update_creep_porosity("2d", {"porosity": 0.1, "c": 3.6}, "t", path=str(porous))   # replaces
    calibration.update_creep_porosity("2d", {"porosity": 0.05, "c": 3.8}, "t", path=str(porous))

    def c(p, energy="full"):
        return calibration.creep_constant(2, energy, p, path=str(cal), porous_path=str(porous))
    assert c(0.0) == c(calibration.CREEP_POROSITY_INTACT) == 4.0
    assert (c(0.05), c(0.1)) == (3.8, 3.6)
    assert c(0.07) is None and c(0.1, "deviatoric") is None
    assert [r["porosity"] for r in json.load(open(porous))["2d"]["rows"]] == [0.05, 0.1]
    # a scene asked for calibrated creep at an unmeasured porosity refuses before it writes anything
    r = scene_runner("glen_creep", "porosity=0.07", "t_end=0.01")
    assert r.rc == 2 and "creep_mode" in r.stderr and "porosity=0.07" in r.stderr, r.stderr
    assert not os.path.exists(r.out)
