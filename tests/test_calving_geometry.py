"""The calving scene's changes to the paper's geometry (issue 16): the waterline notch, the
bed drop and the surface crevasse.

Checks against numbers from outside the code: the particles a notch removes are the notch's
area over the area a particle stands for (a^2 sqrt(3)/2 on the triangular lattice) to within
one row of particles; they sit at the water level in the front face; the bonds left are the
touching pairs of the particles left (distance a on the lattice); a crevasse through the whole
height splits the bond graph into exactly the particles on either side of its plane, and one of
depth d cuts the bonds of the d / (a sqrt(3)/2) rows above its tip (two a row on the triangular
lattice: a vertical line crosses one horizontal bond in each row and one diagonal of the zigzag
between two rows); the default block is the
paper's 30 x 34 lattice; bad values stop with exit status 2 and one line naming the parameter.
"""
import json
import math
import subprocess

import numpy as np
import pytest

from conftest import PY, ROOT, run_scene
from engines.model import front, lattice

A = 1.0
CELL = A * A * math.sqrt(3.0) / 2.0      # area one particle stands for in 2D [m^2]


def block(Lx=30.0, Lz=30.0, dim=2, Ly=1.0):
    return lattice.build_packing((Lx, Ly, Lz), A, dim)


@pytest.mark.parametrize("depth,height", [(3.0, 4.0), (6.0, 4.0), (6.0, 8.0), (10.0, 2.0), (1.0, 10.0)])
def test_notch_removes_its_area(depth, height):
    pk = block()
    cut = front.notch_mask(pk.pos, A, 20.0, depth, height)
    nominal = depth * height / CELL
    # one row of the notch: depth/a particles along x, height/(a sqrt(3)/2) rows along z
    row = max(depth / A, height / (A * math.sqrt(3.0) / 2.0))
    assert abs(int(cut.sum()) - nominal) <= row, (int(cut.sum()), nominal)
    p = pk.pos[cut]
    assert np.all(np.abs(p[:, 2] - 20.0) < 0.5 * height)
    assert np.all(p[:, 0] > 30.0 - depth - A)                 # in the front, the block spans x in [0, 30]


def test_no_notch_and_full_block():
    pk = block()
    assert pk.n == 30 * 34                                     # 30 per row, floor(30 / (sqrt(3)/2)) rows
    assert not front.notch_mask(pk.pos, A, 20.0, 0.0, 4.0).any()
    assert not front.notch_mask(pk.pos, A, 20.0, 3.0, 0.0).any()
    assert front.front_face(pk.pos, A) == pytest.approx(30.25)  # rows end at 30.0 and 30.5


def test_notch_in_3d_cuts_every_layer():
    pk = block(Lx=10.0, Lz=10.0, dim=3, Ly=4.0)
    cut = front.notch_mask(pk.pos, A, 5.0, 2.0, 3.0)
    frac = cut.sum() / pk.n
    assert frac == pytest.approx((2.0 * 3.0) / (10.0 * 10.0), abs=0.03)
    assert len(np.unique(np.round(pk.pos[cut, 1], 6))) == len(np.unique(np.round(pk.pos[:, 1], 6)))


def test_subset_keeps_touching_pairs():
    pk = block()
    cut = front.notch_mask(pk.pos, A, 20.0, 6.0, 4.0)
    sub = lattice.subset(pk, ~cut)
    assert sub.n == pk.n - cut.sum()
    d = np.linalg.norm(sub.pos[sub.bonds[:, 1]] - sub.pos[sub.bonds[:, 0]], axis=1)
    assert np.allclose(d, A) and np.allclose(sub.rest_length, A)
    # every touching pair of the particles left is bonded, and no other
    from scipy.spatial import cKDTree
    pairs = cKDTree(sub.pos).query_pairs(1.01 * A)
    assert {tuple(sorted(p)) for p in pairs} == {tuple(b) for b in sub.bonds.tolist()}


def test_step_floor_covers_the_range():
    pieces = front.step_floor(-100.0, 100.0, 24.0, 0.0, 10.0)
    assert pieces == [(-100.0, 24.0, 0.0), (24.0, 100.0, -10.0)]
    assert front.step_floor(-100.0, 100.0, 200.0, 0.0, 10.0) == [(-100.0, 100.0, 0.0)]


def _calving():
    import importlib.util
    spec = importlib.util.spec_from_file_location("calving_scene", f"{ROOT}/yade_scripts/calving.py")
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    return m


def test_crevasse_through_the_block_splits_it_at_its_plane():
    from engines.model.graph import components
    pk = block()
    cut = front.crevasse_mask(pk.pos, pk.bonds, A, 8.0, 100.0)
    _, comps = components(pk.n, pk.bonds[~cut])
    xc = front.front_face(pk.pos, A) - 8.0
    sizes = sorted(int(c) for c in comps)
    assert sizes == sorted([int((pk.pos[:, 0] < xc).sum()), int((pk.pos[:, 0] >= xc).sum())])


@pytest.mark.parametrize("x_behind,depth", [(8.0, 10.0), (5.0, 15.0), (12.3, 4.0)])
def test_crevasse_cuts_two_bonds_a_row_above_its_tip(x_behind, depth):
    from engines.model.graph import components
    pk = block()
    cut = front.crevasse_mask(pk.pos, pk.bonds, A, x_behind, depth)
    rows = depth / (A * math.sqrt(3.0) / 2.0)
    assert abs(int(cut.sum()) - 2 * rows) <= 2, (int(cut.sum()), rows)
    b = pk.bonds[cut]
    xc = front.front_face(pk.pos, A) - x_behind
    assert np.all(np.minimum(pk.pos[b[:, 0], 0], pk.pos[b[:, 1], 0]) < xc)
    assert np.all(np.maximum(pk.pos[b[:, 0], 0], pk.pos[b[:, 1], 0]) >= xc)
    assert len(components(pk.n, pk.bonds[~cut])[1]) == 1         # a crevasse short of the bed: one block
    assert not front.crevasse_mask(pk.pos, pk.bonds, A, 0.0, depth).any()


@pytest.mark.parametrize("word,name", [("notch_depth=-1", "notch_depth"), ("notch_depth=30", "notch_depth"),
                                       ("notch_height=0", "notch_height"), ("bed_drop_x=-2", "bed_drop_x"),
                                       ("bed_drop_x=30", "bed_drop_x"), ("bed_drop_depth=0", "bed_drop_depth"),
                                       ("bed_drop_x=5 floor=none", "bed_drop_x"),
                                       ("crevasse_x=30", "crevasse_x"), ("crevasse_x=-1", "crevasse_x"),
                                       ("crevasse_x=8 crevasse_depth=30", "crevasse_depth"),
                                       ("crevasse_depth=0", "crevasse_depth")])
def test_bad_geometry_names_the_parameter(word, name):
    from engines.run.params import ParamError, parse
    m = _calving()
    with pytest.raises(ParamError) as e:
        vals, _ = parse(m.TABLE, word.split())
        m.check(vals)
    assert e.value.name == name


@pytest.mark.parametrize("words", [["contact_stiffness=0"], ["contact_stiffness=1.5"],
                                   ["contact_stiffness=0.05"],               # too soft for the mud floor's 1e8 N/m
                                   ["contact_stiffness=0.2", "floor_kn=5e8"]])
def test_bad_contact_stiffness_exits_2(words, tmp_path):
    """Out of range, or too soft for the floor's springs (YADE's series rule could not reach floor_kn):
    one line naming contact_stiffness, exit 2, nothing written."""
    out = tmp_path / "never"
    r = subprocess.run([PY, "yade_scripts/calving.py", *words, f"out={out}"], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2
    assert len(err) == 1 and "'contact_stiffness'" in err[0], err
    assert not out.exists()


def test_bad_notch_exits_2():
    r = subprocess.run([PY, "yade_scripts/calving.py", "notch_depth=30", "out=/nonexistent/never"], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2
    assert len(err) == 1 and "'notch_depth'" in err[0], err


@pytest.mark.slow
def test_bed_drop_floor_in_yade(tmp_path):
    """A short run with bed_drop_x = 6 m: the floor is two boxes, the upper one's top at the block's
    bottom face (z = 0) ending 6 m behind the front face, the lower one 10 m lower (with contacts at a
    tenth of the bonds' stiffness: the ice material's modulus after bonding); the notch run bonds exactly
    the particles left."""
    r = run_scene("calving", tmp_path / "drop", "bed_drop_x=6", "t_end=0.02", "snapshots=[0]",
                  "contact_stiffness=0.1")
    assert r.rc == 0, r.stderr[-2000:]
    info = json.load(open(tmp_path / "drop" / "manifest.json"))["info"]
    assert info["bed_drop"]["x_step_m"] == pytest.approx(30.25 - 6.0)
    assert info["bed_drop"]["depth_m"] == 10.0
    assert info["contact_young_Pa"] == pytest.approx(0.1 * info["micro"]["young"], rel=1e-12)
    r = run_scene("calving", tmp_path / "notch", "notch_depth=6", "t_end=0.02", "snapshots=[0]", "porosity=0")
    assert r.rc == 0, r.stderr[-2000:]
    info = json.load(open(tmp_path / "notch" / "manifest.json"))["info"]
    pk = block()
    sub = lattice.subset(pk, ~front.notch_mask(pk.pos, A, 20.0, 6.0, 4.0))
    assert info["particles"] == sub.n and info["bonds_initial"] == len(sub.bonds)
    r = run_scene("calving", tmp_path / "crevasse", "crevasse_x=8", "crevasse_depth=10", "t_end=0.02",
                  "snapshots=[0]", "porosity=0")
    assert r.rc == 0, r.stderr[-2000:]
    info = json.load(open(tmp_path / "crevasse" / "manifest.json"))["info"]
    assert info["bonds_initial"] == len(pk.bonds) - int(front.crevasse_mask(pk.pos, pk.bonds, A, 8.0, 10.0).sum())


def test_changes_page_bins_and_names():
    """analysis/calving_changes.py: the doubling bins count every fragment once; a run's change in words."""
    from analysis import calving_changes as cc
    counts = np.array([1, 1, 1, 2, 3, 4, 7, 8, 15, 16, 900])
    bins = cc.spectrum_bins(counts)
    assert [b[:2] for b in bins[:4]] == [(1, 1), (2, 3), (4, 7), (8, 15)]
    assert sum(b[2] for b in bins) == counts.size and bins[-1][1] >= counts.max()
    assert cc.change_text({"notch_depth": 3.0, "notch_height": 4.0, "bed_drop_x": 0.0}) == "notch 3 x 4 m"
    assert cc.change_text({}) == "none (paper)"
    assert cc.change_text({"bed_drop_x": 6.0, "bed_drop_depth": 10.0, "contact_stiffness": 0.1}) == \
        "bed drop 6 m, 10 m deeper, contacts × 0.1"
    assert cc.change_text({"contact_stiffness": 1.0}) == "none (paper)"
    # calving.py's own defaults (a = 1 m, porosity 0.01) are no change; others are named
    assert cc.change_text({"a": 1.0, "porosity": 0.01}) == "none (paper)"
    assert cc.change_text({"bed_drop_x": 6.0, "bed_drop_depth": 10.0, "a": 0.5, "porosity": 0.1}) == \
        "bed drop 6 m, 10 m deeper, a = 0.5 m, porosity 0.1"
    assert cc.change_text({"strength_weibull": 0.0}) == "none (paper)"
    assert cc.change_text({"water_level": 20.0}) == "none (paper)"
    assert cc.change_text({"water_level": 10.0}) == "water 10 m deep"
    assert cc.change_text({"bed_drop_x": 6.0, "bed_drop_depth": 10.0, "strength_weibull": 1.5}) == \
        "bed drop 6 m, 10 m deeper, strengths Weibull m = 1.5"
    assert cc.change_text({"fracture_rule": "yade"}) == "none (paper)"
    assert cc.change_text({"fracture_rule": "hidem", "bend_arm": 0.05}) == \
        "HiDEM's rule (stretch + 0.05 m × bending, no shear)"


def _page_result(seed, groups, first=0.2, duration=15.0, broken=500):
    """One run's result as analysis/calving_changes.analyse builds it, from (size, how many) groups
    (every particle 1 kg) used at every stage."""
    from analysis import calving_outcome as co
    c = np.concatenate([np.full(k, s, dtype=np.int64) for s, k in groups])
    spec = co.analyse_spectrum(c, c.astype(float))
    r = {"name": f"run{seed}", "damping": "D=0.258", "eps_c": 2e-4, "change": "bed drop", "seed": seed, "dim": 2,
         "particles": int(c.sum()), "bonds_broken": broken, "bonds_initial": 3000, "first_crack_s": first,
         "duration_s": duration, "speed": None, "wall_s": 1.0, "early": {"t": 5.0, **spec},
         "mid": {"t": 7.0, **spec} if broken else None, "late": {"t": 20.0, **spec}}
    r["sequence"] = [{"t": 20.0, **spec}]
    r["peak"] = r["sequence"][0]
    r["criteria"] = co.paper_criteria(r)
    r["criteria_mid"] = co.paper_criteria(r, early="mid")
    return r


def test_changes_page_counts_each_cells_seeds_per_criterion():
    """The per-cell criteria table counts, per criterion, the seeds whose own row meets it (the rows are
    the issue's six criteria): a seed that calves with Eq. 2's 1.5, one whose block stays whole, and one
    that calves too fast."""
    from analysis import calving_changes as cc
    calving = ((700, 1),) + tuple((s, max(1, int(round(400 * s ** -1.5)))) for s in range(2, 60))
    whole = ((1000, 1),)
    rs = [_page_result(1, calving), _page_result(2, whole, first=None, duration=None, broken=0),
          _page_result(3, calving, duration=6.0)]
    assert all(ok for ok, _ in rs[0]["criteria"].values())            # the synthetic event meets every one
    page = cc.render(rs, [], page="overhang")
    head, row = [ln for ln in page.split("### Per cell: seeds meeting each criterion")[1].splitlines()
                 if ln.startswith("| ")][:2]
    cells = dict(zip([c.strip() for c in head.strip("|").split("|")], [c.strip() for c in row.strip("|").split("|")]))
    assert cells["crack"] == "2/3" and cells["first crack ≤ 1 s"] == "2/3" and cells["duration 10-20 s"] == "1/3"
    assert cells["singles ≤ 20 %"] == "3/3" and cells["all"] == "1/3" and cells["all, mid"] == "1/3"
