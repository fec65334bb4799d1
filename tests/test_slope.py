"""Slope and surge (issue 5): bed friction patches, overburden, run classifier, bad input."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis import slope_classify
from engines.model import bed

TILT = np.pi / 10
G = 9.81
SMALL = ["Lx=20", "Lz=10", "a=2", "creep=0", "overburden=0", "record_every=0.02", "snapshots=[0]"]


def com_acceleration(out, until=None):
    ts = pd.read_csv(out + "/timeseries.csv")
    if until is not None:
        ts = ts[ts["t"] <= until]
    c = np.polyfit(ts["t"], ts["x_com"], 2)
    return 2 * c[0], ts


def test_frictionless_block_accelerates_at_g_sin_theta(scene_runner):
    """Without local damping (Cundall's local damping removes D |F| against the velocity
    from every particle's internal forces, which is not momentum-conserving: -3.2 % with
    the scene's D = 0.1 on this block) the centre of mass accelerates at g sin(theta)."""
    r = scene_runner("slope", *SMALL, "anchor_top=0", "local_damping=0", "t_end=0.6")
    assert r.rc == 0, r.stderr
    s = r.summary
    assert s["first_fracture_s"] is None or s["first_fracture_s"] > 0.3
    a = s["early_acceleration"]["a_x_m_s2"]
    assert a == pytest.approx(G * np.sin(TILT), rel=0.02), s["early_acceleration"]
    # the class's measure on the same analytic slide: the intact block is the largest piece, and it
    # moves at g sin(theta) t, a slide ratio of 1
    ts = pd.read_csv(r.out + "/timeseries.csv")
    assert (ts["n_largest"] == s["particles"]).all()
    np.testing.assert_allclose(ts["v_largest"], ts["vx_com"], rtol=1e-9, atol=1e-12)
    c = s["classification"]
    assert c["class"] == "surging" and c["r_final"] == pytest.approx(1.0, rel=0.03), c


def test_fully_anchored_block_does_not_slide(scene_runner):
    r = scene_runner("slope", *SMALL, "anchor_top=0", "anchor_fraction=1", "t_end=1.0")
    assert r.rc == 0, r.stderr
    ts = pd.read_csv(r.out + "/timeseries.csv")
    # a free block slides 1/2 g sin(theta) t^2 = 1.5 m in 1 s; the anchored one only deflects
    # elastically (bond shear and the bed's tangential springs: about 1 mm) and comes to rest
    assert abs(ts["x_com"].iloc[-1] - ts["x_com"].iloc[0]) < 5e-3
    assert abs(ts["vx_com"].iloc[-5:]).max() < 1e-3
    assert json.load(open(r.out + "/summary.json"))["classification"]["class"] == "quiescent"
    idx = pd.read_csv(r.out + "/snapshots/snapshots.csv")
    p0 = pd.read_csv(r.out + "/snapshots/" + idx["particles"].iloc[0])
    p1 = pd.read_csv(r.out + "/snapshots/" + idx["particles"].iloc[-1])
    base = p0["z"] < p0["z"].min() + 0.5
    assert (p1["x"] - p0["x"])[base].abs().max() < 2e-3


def test_overburden_total_force(scene_runner):
    """On a flat frictionless bed without damping the centre of mass accelerates at
    F/M, F the overburden total rho g H^2/2 W (a measured, not a summed, force), and the
    energy the block gains is the work of that force on the edge (no dissipation: measured
    6.465e4 J, between the 6.443e4 and 6.489e4 J of the edge's least and largest push)."""
    r = scene_runner("slope", *SMALL[:4], "overburden=1", "tilt=0", "anchor_top=0", "local_damping=0",
                     "record_every=0.01", "snapshots=[0]", "t_end=0.3")
    assert r.rc == 0, r.stderr
    m = r.manifest
    ob = m["info"]["overburden"]
    H, W = ob["height_m"], ob["width_m"]
    F = 0.5 * 917.0 * G * H ** 2 * W
    a, ts = com_acceleration(r.out)
    assert ts["bonds"].iloc[-1] == ts["bonds"].iloc[0]          # nothing broke: nothing dissipated
    gain, w_lo, w_hi = energy_gain_and_edge_work(r.out, tilt=0.0)
    assert w_lo * (1 - 1e-3) < gain < w_hi * (1 + 1e-3), (gain, w_lo, w_hi)
    M = m["info"]["total_mass_kg"]
    assert a * M == pytest.approx(F, rel=0.01)


@pytest.mark.parametrize("dim", [2, 3])
def test_overburden_acts_at_a_third_of_the_height(dim):
    """Hydrostatic pressure rho g cos(theta) depth on the edge: its resultant acts at H/3 above
    the base (first moment of the triangle, int_0^H (H - z) z dz / int_0^H (H - z) dz), which
    the lumped row forces at the edge particles' heights approach at second order in a/H
    (measured: 0.19 (a/H)^2).  A uniform pressure would put it at H/2."""
    from engines.model import lattice
    errs = []
    for a in (5.0, 2.5, 1.25) if dim == 2 else (5.0, 2.5):
        pk = lattice.build_packing((200.0, 10.0, 50.0), a, dim)
        zb = float(pk.pos[:, 2].min() - 0.5 * a)
        H = pk.size[2]
        ids, fx = bed.overburden_forces(pk.pos, a, zb, zb + H, pk.size[1], 917.0, G * np.cos(TILT))
        assert len(ids) == len(np.unique(np.round(pk.pos[:, 1:] / (0.05 * a)), axis=0))   # one per edge line
        xrow = np.array([pk.pos[np.all(np.isclose(pk.pos[:, 1:], pk.pos[i, 1:]), axis=1), 0].min() for i in ids])
        assert np.array_equal(pk.pos[ids, 0], xrow)                                      # the upslope end
        assert np.all(np.diff(fx[np.argsort(pk.pos[ids, 2], kind="stable")]) <= 1e-9 * fx.max())  # deeper push harder
        z_cp = float((fx * (pk.pos[ids, 2] - zb)).sum() / fx.sum())
        err = z_cp / H - 1.0 / 3.0
        assert abs(err) < 0.25 * (a / H) ** 2, (dim, a, z_cp / H)
        errs.append(err)
    for e1, e2 in zip(errs, errs[1:]):
        assert 3.0 < e1 / e2 < 5.0        # halving a quarters the error: second order


def test_anchor_intervals():
    assert bed.anchor_intervals(200, 50, 0.0, 4) == [(0.0, 50.0)]
    assert bed.anchor_intervals(200, 50, 1.0, 4) == [(0.0, 200.0)]
    iv = bed.anchor_intervals(200, 50, 0.4, 3)
    assert len(iv) == 4 and sum(b - a for a, b in iv[1:]) == pytest.approx(0.4 * 150)
    assert bed.tiles(-10, 100, [(0, 50)]) == [(-10, 0, False), (0, 50, True), (50, 100, False)]


@pytest.mark.parametrize("words,name", [(["anchors=[-5,10]"], "anchors"), (["anchors=[990,1010]"], "anchors"),
                                        (["anchors=[1,2,3]"], "anchors"), (["anchor_top=300"], "anchor_top"),
                                        (["floor=none"], "floor"), (["anchor_fraction=1.5"], "anchor_fraction")])
def test_bad_bed_refused(scene_runner, words, name):
    r = scene_runner("slope", *words)
    assert r.rc == 2, r.stderr
    lines = [ln for ln in r.stderr.strip().splitlines() if not ln.startswith("Using python")]
    assert len(lines) == 1 and f"'{name}'" in lines[0], r.stderr


# ---------------------------------------------------------------- classifier (no YADE)
T = np.linspace(0, 100, 401)


def test_classifier_surging():
    e = 1e6 * (1 + T) ** 2            # crosses 1e8 at t = 9
    c = slope_classify.classify_run(T, e, 1e8)
    assert c["class"] == "surging" and c["t_switch"] is None


def test_classifier_quiescent_with_calving_spike():
    e = 1e5 + 5e8 * np.exp(-((T - 10) / 2) ** 2)   # a calving front: a spike that dies out
    c = slope_classify.classify_run(T, e, 1e8)
    assert c["class"] == "quiescent" and c["t_cross_first"] == pytest.approx(8.5, abs=1)


def test_classifier_switched():
    e = np.where(T < 60, 1e5, 1e5 + 1e7 * (T - 60) ** 2)      # above 1e8 from t ~ 63
    e[300] = 1e4                                               # a one-record dip is ignored
    c = slope_classify.classify_run(T, e, 1e8)
    assert c["class"] == "switched" and c["t_switch"] == pytest.approx(63.25, abs=0.3)


def test_classifier_refuses_bad_input():
    with pytest.raises(ValueError):
        slope_classify.classify_run(T, T[:-1], 1.0)
    with pytest.raises(ValueError):
        slope_classify.classify_run(T, T, 0.0)


def test_elastic_mask():
    b0 = np.array([[0, 1], [1, 2], [2, 3]])
    assert slope_classify.elastic_mask(4, b0, b0[[0, 2]]).tolist() == [True, False, False, True]


def energy_gain_and_edge_work(out, tilt=TILT, rho=917.0):
    """(Etot(t_end) - Etot(0), lower and upper bounds on the work of the overburden) of a run
    with overburden=1: the hydrostatic total rho g cos(tilt) H^2/2 W times the smallest and
    the largest downslope displacement of an upslope edge particle (the least-x particle of
    each row, found here from the t = 0 snapshot; the forces are constant and all push
    along +x).  Without creep, the only other external force on a frictionless bed is
    gravity (in Epot); local damping and bond failure only dissipate."""
    with open(out + "/manifest.json") as f:
        ob = json.load(f)["info"]["overburden"]
    ts = pd.read_csv(out + "/timeseries.csv")
    idx = pd.read_csv(out + "/snapshots/snapshots.csv")
    p0 = pd.read_csv(out + "/snapshots/" + idx["particles"].iloc[0])
    p1 = pd.read_csv(out + "/snapshots/" + idx["particles"].iloc[-1])
    assert idx["t"].iloc[-1] == pytest.approx(ts["t"].iloc[-1])
    row = np.round(p0["z"] / 0.01).astype(int)
    edge = p0.groupby(row)["x"].idxmin().to_numpy()
    H, W = ob["height_m"], ob["width_m"]
    F = 0.5 * rho * G * np.cos(tilt) * H ** 2 * W
    dx = (p1["x"] - p0["x"])[edge]
    return ts["Etot"].iloc[-1] - ts["Etot"].iloc[0], F * float(dx.min()), F * float(dx.max())


def test_slope_restart_equals_uninterrupted(scene_runner):
    """The bed survives O.save/O.load; the overburden's permanent forces do not and are re-applied.
    With several bed boxes a restarted run sums contact forces in another order after O.load:
    equal to round-off (measured 2e-12 relative), not bit for bit (bitwise with a single box)."""
    words = ["Lx=20", "Lz=10", "a=2", "creep=0", "anchor_top=5", "overburden=1", "record_every=0.02",
             "snapshots=[0]"]
    full = scene_runner("slope", *words, "t_end=0.4", sub="full")
    half = scene_runner("slope", *words, "t_end=0.2", sub="split")
    rest = scene_runner("slope", *words, "t_end=0.4", "restart=1", sub="split")
    assert full.rc == 0 and half.rc == 0 and rest.rc == 0, rest.stderr
    # it resumed from the half run's checkpoint (engines/run/outputs.py warns when it starts over
    # instead, and a run from t = 0 would pass the comparisons below too)
    assert "starting from t=0" not in rest.stderr
    a, b = pd.read_csv(full.out + "/timeseries.csv"), pd.read_csv(rest.out + "/timeseries.csv")
    assert a.shape == b.shape and (a["bonds"] == b["bonds"]).all()
    np.testing.assert_allclose(b.to_numpy(), a.to_numpy(), rtol=1e-9, atol=1e-9)
    one = ["anchor_top=0"] + [w for w in words if not w.startswith("anchor_top")]
    f1 = scene_runner("slope", *one, "t_end=0.4", sub="full1")
    h1 = scene_runner("slope", *one, "t_end=0.2", sub="split1")
    # the half run, on a frictionless bed, before the restart overwrites its outputs: energy
    # balance (measured: gain 5.20e4 J of at most 6.08e4 J edge work, local damping D = 0.1
    # dissipating the rest), and the block slides downslope (gravity and the push both act so)
    assert h1.rc == 0, h1.stderr
    with open(h1.out + "/checkpoint.json") as f:
        assert json.load(f)["t"] == pytest.approx(0.2, abs=0.01)      # what the restart resumes from
    gain, _, work = energy_gain_and_edge_work(h1.out)
    assert gain <= work, (gain, work)
    ts = pd.read_csv(h1.out + "/timeseries.csv")
    assert ts["x_com"].iloc[-1] > ts["x_com"].iloc[0] and (ts["vx_com"].iloc[1:] > 0).all()
    r1 = scene_runner("slope", *one, "t_end=0.4", "restart=1", sub="split1")
    assert r1.rc == 0 and "starting from t=0" not in r1.stderr, r1.stderr
    assert r1.read("timeseries.csv") == f1.read("timeseries.csv")


def test_slide_classifier_tells_a_sliding_block_from_creep_and_a_late_release():
    """The slide ratio r = v_L / (g sin(theta) t) is 1 for a free slide from rest (any damping below 1
    scales it), and falls as 1/t for a block creeping at a steady speed."""
    gp = G * np.sin(TILT)
    c = slope_classify.classify_slide(T, 0.5 * gp * T, gp)               # damped slide: r = 0.5
    assert c["class"] == "surging" and c["r_final"] == pytest.approx(0.5)
    c = slope_classify.classify_slide(T, np.full_like(T, 0.5), gp)        # creeping at 0.5 m/s
    assert c["class"] == "quiescent" and c["r_final"] == pytest.approx(0.5 / (gp * 100))
    late = slope_classify.classify_slide(T, np.where(T < 50, 0.1, 0.1 + gp * (T - 50)), gp)
    assert late["class"] == "switched" and 50 < late["t_switch"] < 60, late     # r = 0.1 at t = 55.6
    with pytest.raises(ValueError):
        slope_classify.classify_slide(T, T, 0.0)


def test_slide_classifier_calls_a_block_ground_to_debris_disintegrated():
    gp = G * np.sin(TILT)
    n = 1000
    nl = np.where(T < 40, n, np.maximum(2, n - 20 * (T - 40))).astype(int)    # below 100 from t = 85
    c = slope_classify.classify_slide(T, 0.15 * gp * T, gp, n_largest=nl, n=n)
    assert c["class"] == "disintegrated" and c["t_switch"] == pytest.approx(85.25, abs=0.3), c
    kept = slope_classify.classify_slide(T, 0.7 * gp * T, gp, n_largest=np.full_like(T, 490), n=n)
    assert kept["class"] == "surging"          # a surging block that shed half its mass as debris


def test_sweep_table_is_the_same_whichever_figure_is_drawn(scene_runner, tmp_path):
    """make -j draws Figs. 5, 6, 7 and 3B in parallel calls of analysis/slope_plots.py, each writing
    sweep.json whole: every call must write the same table, or the last writer drops the others' entries
    (the results page then lost Fig. 3B's fit)."""
    sweep = tmp_path / "sweep"
    for f in ("0.0", "1.0"):
        r = scene_runner("slope", "Lx=40", "Lz=10", "a=2", "t_end=1.0", "creep=0", "bed_length=200", "anchor_top=10",
                         f"anchor_fraction={f}", "local_damping=0.1", sub=f"sweep/f{f}")
        assert r.rc == 0, r.stderr
    root = Path(__file__).resolve().parent.parent
    tables = []
    for fig in ("fig5", "fig6", "fig7", "fig3b"):
        out = tmp_path / f"{fig}.json"
        p = subprocess.run([sys.executable, str(root / "analysis" / "slope_plots.py"), str(sweep),
                            f"figdir={tmp_path / 'figs'}", f"only={fig}", f"out={out}"],
                           capture_output=True, text=True, cwd=root, timeout=300)
        assert p.returncode == 0, p.stderr
        tables.append(json.loads(out.read_text()))
    assert tables[0]["fig5_run"] == "f0.0" and tables[0]["fig6_run"] == "f1.0"
    assert all(t == tables[0] for t in tables[1:])
