"""Records that follow the bonds (engines/run/runner.py ``bond_scan``, ``record_scan=auto``) against records
that read every interaction (``record_scan=full``), and the YADE behaviour the following rests on
(tests/bond_states.py)."""
import json
import os
import subprocess

import pandas as pd
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = "/usr/bin/python3"
ENV = {**os.environ, "CI": "1"}


def test_yade_marks_every_broken_bond():
    """A tensile break resets the interaction (phys None, not real, iterMadeReal -1), a shear break flags the
    phys it keeps (cohesionBroken, iterMadeReal unchanged), and a new touch of a pair whose bond broke gets a
    new iterMadeReal and a phys without cohesion: in each case FollowedBonds.intact says broken, so a
    followed bond is never counted after it broke."""
    r = subprocess.run([PY, "tests/bond_states.py"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout.strip().splitlines()[-1])
    assert s["registry"] == [[0, 1], [2, 3]] and s["start"] == [True, True] and s["born"] == [0, 0]
    a = s["after"]
    assert a["A_phys_none"] and not a["A_real"] and a["A_made"] == -1
    assert a["B_real"] and a["B_broken"] and a["B_made"] == 0
    assert a["flags"] == [False, False] and a["countReal"] == 1
    t = s["retouch"]
    assert t["real"] and t["new_phys_broken"] and t["made"] > 0 and t["flags"] == [False, False]


def test_yade_overlap_ratio_skips_boxes_and_uses_the_harmonic_radius():
    """utils.maxOverlapRatio divides a sphere pair's penetration by 2 r1 r2 / (r1 + r2), not by the smaller
    radius, and skips sphere-box contacts (-1 with no sphere pair): so the followed record uses it only on equal
    radii and adds the floor contacts itself (wall_overlap)."""
    r = subprocess.run([PY, "tests/overlap_ratio.py"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout.strip().splitlines()[-1])
    u = s["unequal"]
    assert u["real"] == 1 and u["pen"][0] == pytest.approx(0.01, abs=1e-12)
    assert u["max_overlap_ratio"] == pytest.approx(0.01 / (2 * 0.5 * 1.0 / 1.5), rel=1e-9)   # 0.015, not 0.02
    b = s["box"]
    assert b["real"] == 1 and b["pen"][0] == pytest.approx(0.05, abs=1e-12) and b["max_overlap_ratio"] == -1.0
    both = s["both"]
    assert both["real"] == 2 and both["max_overlap_ratio"] == pytest.approx(0.015, rel=1e-9)
    assert both["wall_overlap"] == pytest.approx(0.05 / 0.5, rel=1e-9)


def _run(out, *words):
    r = subprocess.run([PY, "yade_scripts/calving.py", *words, f"out={out}"], cwd=ROOT, env=ENV,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    with open(out / "manifest.json") as f:
        return json.load(f), pd.read_csv(out / "timeseries.csv")


def _bond_sets(out):
    d = out / "snapshots"
    return [set(open(d / f).read().splitlines()[1:]) for f in sorted(os.listdir(d)) if f.endswith("_bonds.csv")]


def test_followed_records_equal_full_scans_through_a_breakup(tmp_path):
    """The calving block at the paper's start with eps_c = 5e-5 breaks more than a third of its bonds into
    hundreds of pieces in its first second, against the floor: bond, contact and fragment counts are the full
    scan's at every record, the snapshots hold the same bonds, and the largest overlap differs by no more than
    the bound the manifest states."""
    words = ["prestress=none", "eps_c=5e-5", "t_end=1", "snapshots=[0.5]",
             # the model this breakup was measured under (calving.py's defaults until issue 16's full model)
             "fracture_rule=yade", "dashpot=0", "local_damping=-1", "damp_gravity=1", "porosity=0.01", "E=1e9"]
    mf, fol = _run(tmp_path / "auto", *words)
    mf_full, full = _run(tmp_path / "full", *words, "record_scan=full")
    info = mf["info"]["record_scan"]
    assert info["mode"] == "follow" and mf_full["info"]["record_scan"]["mode"] == "full"
    assert fol["bonds"].iloc[-1] < 0.7 * fol["bonds"].iloc[0] and fol["fragments"].iloc[-1] > 50
    for c in ("bonds", "contacts", "fragments"):
        assert (fol[c] == full[c]).all(), c
    assert (fol["max_overlap"] - full["max_overlap"]).abs().max() <= info["max_overlap_offset_bound"] * (1 + 1e-9)
    assert 0 < info["max_overlap_offset_bound"] < 1e-5
    assert _bond_sets(tmp_path / "auto") == _bond_sets(tmp_path / "full")


@pytest.mark.parametrize("scene,words,reason", [
    ("calving.py", ["t_end=0.01", "prestress=cryostatic"], "rest offset"),   # the cryostatic prestress moves unp
    ("block.py", ["creep=1", "t_end=0.01"], "creep"),                  # refreezing bonds pairs
])
def test_records_scan_everything_where_bonds_may_form_or_rest_offset(scene, words, reason, tmp_path):
    out = tmp_path / "run"
    r = subprocess.run([PY, f"yade_scripts/{scene}", *words, f"out={out}"], cwd=ROOT, env=ENV,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    with open(out / "manifest.json") as f:
        info = json.load(f)["info"]["record_scan"]
    assert info["mode"] == "full" and reason in info["reason"]
