"""Fracture of crept bonds (engines/yade/creep.py creep_fracture; criteria: engines/model/creep.py).

Reference: energy conservation.  Two spheres, the bond resting at an overlap of 0.2 R (crept in
compression), one sphere pulled away with a kinetic energy of 4x the bond's elastic energy at
its strength; nothing else acts, so the kinetic energy once the spheres are apart cannot exceed
the initial one.  YADE's fragile bond (law) erases the pair at the break while the spheres
overlap and recreates it without rest overlap: the repulsion multiplies the energy by about
1e4.  The ductile bond broken at the creep pass (pass, the default) loses energy, as it must.
"""
import json
import os
import subprocess

import pandas as pd

from conftest import PY, ROOT


def pair(mode):
    p = subprocess.run([PY, os.path.join(ROOT, "tests", "crept_pair.py"), mode], capture_output=True, text=True,
                       timeout=300, env=dict(os.environ, OMP_NUM_THREADS="1"), cwd=ROOT)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1])


def test_pass_breaks_a_crept_bond_without_a_kick():
    r = pair("pass")
    assert r["broke"] and r["apart"] and r["fractured_by_pass"] == 1
    assert r["ek"] <= r["ek0"]
    assert r["ek"] >= 0.25 * r["ek0"]       # it did separate: the bond took at most its share


def test_law_kicks_a_crept_bond_apart():
    """Why pass is the default: YADE 2023.02a's fragile break of an overlapping crept bond."""
    r = pair("law")
    assert r["broke"] and r["apart"]
    assert r["ek"] > 100 * r["ek0"]


def test_crept_slope_keeps_its_bonds(scene_runner):
    """The Figs. 5-6 block, fully anchored, creep on: with the law's kick 95 % of the bonds were
    gone by 3 s (measured); with the pass, fractures stay at the front.  The fraction left at 3 s
    is chaotic (the front's fracture cascade): measured 0.888 at the default dt and 0.888-0.904
    with dt moved by -5, -2, -1, +1, +2, +5 ulp (7 runs), so the bound is 0.85, well clear of
    the 0.05 of the law's kick.  Run with the C' damping mapping (D = 0.044), under which the
    front breaks within 3 s; with the scene's D = 0.1 the first creep-pass fracture comes at 6 s."""
    r = scene_runner("slope", "anchor_fraction=1.0", "t_end=3", "record_every=0.5", "local_damping=-1")
    assert r.rc == 0, r.stderr
    ts = pd.read_csv(r.out + "/timeseries.csv")
    assert ts["bonds"].iloc[-1] > 0.85 * ts["bonds"].iloc[0]
    assert ts["fractured"].iloc[-1] > 0           # the pass does break bonds
    assert r.manifest["status"] == "complete"


# ------------------------------------------------------------------ the criteria (engines/model/creep.py)
def test_fracture_criteria_by_hand():
    """kn = 1e6 N/m, normalAdhesion 100 N, shearAdhesion 50 N, tan(phi) = 0.5, tol 1e-12 m.
    Bond 0: F_n = -100 N (at its tensile strength) breaks; 1: F_n = -99 N holds; 2: F_n = +20 N,
    shear strength 50 + 10 = 60 N, |F_s| = 60 N breaks; 3: same with |F_s| = 59 N holds;
    4: F_n = -40 N, strength 50 - 20 = 30 N, |F_s| = 31 N breaks; 5: F_n = -150 N with
    normalAdhesion 1e3 N: shear strength max(50 - 75, 0) = 0, breaks at F_s = 0; 6: rest overlap
    lowered by 1e-9 m since the last pass (a tensile yield) breaks; 7: raised by 1e-9 m holds;
    8: no previous value holds."""
    import numpy as np
    from engines.model import creep
    kn = 1e6
    pen = np.array([-1e-4, -0.99e-4, 2e-5, 2e-5, -4e-5, -1.5e-4, 0.0, 0.0, 0.0])
    unp = np.zeros(9)
    fs = np.array([0.0, 0.0, 60.0, 59.0, 31.0, 0.0, 0.0, 0.0, 0.0])
    nadh = np.array([100.0] * 5 + [1e3] + [100.0] * 3)
    prev = np.array([np.nan] * 6 + [1e-9, -1e-9, np.nan])
    sadh = np.array([200.0, 200.0] + [50.0] * 7)
    got = creep.fracture_mask(pen, unp, fs ** 2, nadh, sadh, np.full(9, 0.5), prev, kn, 1e-12)
    assert got.tolist() == [True, False, True, False, True, True, True, False, False]
