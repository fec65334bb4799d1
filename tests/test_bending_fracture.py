"""HiDEM's fracture rule (``fracture_rule=hidem``, engines/yade/bending_fracture.py) against YADE's own law and
HiDEM's numbers.

Numbers from outside the engine:
  * in pure tension both rules must break a bond at the same step, where YADE's C++ law breaks it: at a stretch
    of eps_c a (the strength both read);
  * in pure bending YADE's law never breaks a bond (tests/test_bond_bending.py), HiDEM's rule breaks it at the
    relative rotation eps_c a / 0.05 m (joeatodd/HiDEM src/wave2.f90: LOAD = (DL - L) + 0.05 MAXV > 2e-4 SCL);
  * in pure shear YADE's law breaks a bond where ks u reaches its shear adhesion, and HiDEM's rule has no shear
    term: the bond must outlast that offset by far (its stretch there is u^2 / 2a, some 1e-4 of eps_c a);
  * on the 12 m block of tests/test_fracture_start.py, whose static Poisson stretch exceeds eps_c, the live
    block cracks under HiDEM's rule too, and with fracture_start no bond breaks before it.
"""
import json
import os
import subprocess

import pandas as pd
import pytest

from conftest import run_scene

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = "/usr/bin/python3"


@pytest.fixture(scope="module")
def pair():
    r = subprocess.run([PY, "tests/hidem_pair.py"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_tension_breaks_where_yades_law_does(pair):
    y, h = pair["pull"]["yade"]["broke"], pair["pull"]["hidem"]["broke"]
    assert y is not None and h is not None
    assert h["t"] == pytest.approx(y["t"], abs=0.5 * pair["dt"])           # the same step
    assert h["stretch"] == pytest.approx(pair["eps_c"] * pair["a"], abs=2 * 1e-3 * pair["dt"])


def test_bending_breaks_at_hidems_rotation(pair):
    assert pair["bend"]["yade"]["broke"] is None                          # YADE's law: never by bending
    h = pair["bend"]["hidem"]["broke"]
    theta_c = pair["eps_c"] * pair["a"] / 0.05                             # HiDEM: 0.05 m x rotation = strength
    assert h is not None and h["stretch"] == pytest.approx(0.0, abs=1e-12)
    assert h["rotation"] == pytest.approx(theta_c, abs=3 * 0.1 * pair["dt"])   # within 3 steps of 0.1 rad/s


def test_shear_does_not_break_under_hidem(pair):
    y = pair["shear"]["yade"]["broke"]
    s = pair["shear"]["yade"]
    assert y is not None and s["ks"] * y["offset"] == pytest.approx(s["shear_adhesion"], rel=0.01)
    assert pair["shear"]["hidem"]["broke"] is None                        # intact to an offset of 1e-3 m:
    assert 1e-3 > 4 * y["offset"]                                          # four times YADE's shear break


WORDS = ["Lx=12", "Lz=12", "water_level=1", "rho=1000", "eps_c=3e-5", "prestress=none", "local_damping=0.1",
         "record_every=0.02", "snapshots=[0.5]", "early_time=0.5", "t_end=1.2", "fracture_rule=hidem"]
T0 = 0.6


def broken(r):
    ts = pd.read_csv(r.path("timeseries.csv"))
    return ts["t"].to_numpy(), r.manifest["info"]["bonds_initial"] - ts["bonds"].to_numpy()


def test_block_cracks_and_the_settled_start_holds(tmp_path):
    live = run_scene("calving", tmp_path / "live", *WORDS)
    settled = run_scene("calving", tmp_path / "settled", *WORDS, f"fracture_start={T0}")
    for r in (live, settled):
        assert r.rc == 0, r.stderr[-2000:]
        info = r.manifest["info"]["bending_fracture"]
        assert info["bonds_held"] == r.manifest["info"]["bonds_initial"] and info["rule"] == "hidem"
        assert "fracture_start" not in r.manifest["info"]          # the settled-start engine stays out
    t, b = broken(live)
    assert b[t < T0].max() > 0
    assert live.manifest["info"]["bending_fracture"]["bonds_broken"] == b[-1]
    t, b = broken(settled)
    assert (b[t < T0 - 1e-9] == 0).all() and b[-1] > 0
    assert settled.summary["first_fracture_s"] >= T0


def test_hidem_refuses_3d(tmp_path):
    out = tmp_path / "run"
    p = subprocess.run([PY, os.path.join(ROOT, "yade_scripts", "calving.py"), f"out={out}", "dim=3",
                        "fracture_rule=hidem"], capture_output=True, text=True, env=dict(os.environ, CI="1"),
                       timeout=120)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1 and "'fracture_rule'" in lines[0], p.stderr
    assert not out.exists()



def test_yade_has_no_bulk_orientation_read():
    """Why the pass reads the particles' orientations one State at a time (its main cost): YADE 2023.02a's utils
    read positions in bulk (coordsAndDisplacements) but have no reader of orientations or rotations.  The names
    that match are writers of one body (setBodyOrientation), a random draw (randomOrientation), the math type
    (Quaternion), engines and physics classes, and 'vectorize' (matched by its letters)."""
    code = ("import sys, json; sys.path.insert(0, '.'); from engines.yade import env; env.load(1); "
            "import yade._utils as yu, yade.utils as u; "
            "print(json.dumps([hasattr(yu, 'coordsAndDisplacements'), sorted({n for m in (yu, u) for n in dir(m) "
            "if any(k in n.lower() for k in ('ori', 'rot', 'quat'))})]))")
    r = subprocess.run([PY, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    bulk_positions, names = json.loads(r.stdout.strip().splitlines()[-1])
    assert bulk_positions
    others = {"setBodyOrientation", "randomOrientation", "Quaternion", "vectorize"}
    readers = {n for n in names if n not in others and not n.endswith(("Engine", "Collider", "Phys"))}
    assert readers == set(), readers
