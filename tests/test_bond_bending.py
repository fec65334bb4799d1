"""A bending moment never breaks a bond in YADE 2023.02a (tests/moment_bonds.py): the fact behind engines/yade/block.py's
"moments never break a bond in this YADE version", where HiDEM's breaking rule has a bending term (issue 16)."""
import json
import os
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_a_bent_bond_stays_intact_far_past_any_strength():
    """Two bonded spheres turned against each other without slip: the bending moment follows kr * theta with no
    normal or shear force, and the fragile bond stays intact and real up to 0.2 rad, 50 times the relative rotation
    at which HiDEM's 0.05 a |dtheta| term alone reaches eps_c a at eps_c = 2e-4, with a moment whose couple over the
    radius is some 600 times the normal adhesion.  The bond's physics has no moment strength to set."""
    r = subprocess.run(["/usr/bin/python3", "tests/moment_bonds.py"], cwd=ROOT, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout.strip().splitlines()[-1])
    assert not any("roll" in a.lower() and "adhesion" in a.lower() for a in s["phys_attributes"])
    assert not any("twist" in a.lower() and "adhesion" in a.lower() for a in s["phys_attributes"])
    for st in s["stages"]:
        assert st["real"] and not st["broken"]
        assert st["moment"] == pytest.approx(s["kr"] * st["rotation"], rel=0.01)
        assert st["normal_force"] < 1e-6 * s["normalAdhesion"] and st["shear_force"] < 1e-6 * s["shearAdhesion"]
    last = s["stages"][-1]
    assert last["rotation"] >= 0.2 and last["moment"] / 0.5 > 100 * s["normalAdhesion"]
