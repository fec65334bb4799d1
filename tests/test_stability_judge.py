"""The stability matrix's independent judgement (analysis/stability_judge.py): the energy
budget is fixed by the state at t = 0, so a run that blows up cannot raise it; and the
study's option parsing (yade_scripts/studies/stability.py)."""
import json
import math
import os
import subprocess

import numpy as np

from conftest import PY, ROOT
from analysis import stability_judge as sj

R = 0.5          # particle radius of the synthetic runs [m]
M = 1000.0       # particle mass [kg]


def params(**kw):
    p = {"g": 9.81, "tilt": 0.0, "floor": "rigid", "water": False, "water_level": 20.0, "rho_w": 1028.0,
         "rho": 917.0}
    p.update(kw)
    return p


def write_run(out, pos, rows, prm, L=2.0, final_pos=None):
    """A run folder as engines/run/runner.py writes it: manifest, timeseries, snapshots at t = 0 and the end."""
    os.makedirs(os.path.join(out, "snapshots"))
    with open(os.path.join(out, "manifest.json"), "w") as f:
        json.dump({"scene": "block", "status": "complete", "parameters": {k: {"value": v} for k, v in prm.items()},
                   "info": {"block_size_effective_m": [L, 1.0, L], "total_mass_kg": M * len(pos)}}, f)
    with open(os.path.join(out, "timeseries.csv"), "w") as f:
        f.write("t,step,Ekin,Eel,Epot,Etot,bonds,contacts,fragments,max_overlap\n")
        for t, ek, el, ep in rows:
            f.write(f"{t!r},1,{ek!r},{el!r},{ep!r},{ek + el + ep!r},4,4,1,0.01\n")
    snaps = [(0.0, pos), (rows[-1][0], pos if final_pos is None else final_pos)]
    with open(os.path.join(out, "snapshots", "snapshots.csv"), "w") as f:
        f.write("index,t,step,particles,bonds\n")
        for k, (t, p) in enumerate(snaps):
            f.write(f"{k},{t!r},1,{k:04d}_particles.csv,{k:04d}_bonds.csv\n")
            with open(os.path.join(out, "snapshots", f"{k:04d}_particles.csv"), "w") as g:
                g.write("id,x,y,z,radius,mass,vx,vy,vz\n")
                for i, (x, y, z) in enumerate(p):
                    g.write(f"{i},{x!r},{y!r},{z!r},{R!r},{M!r},0.0,0.0,0.0\n")
            with open(os.path.join(out, "snapshots", f"{k:04d}_bonds.csv"), "w") as g:
                g.write("id1,id2\n")


def self_referential_accepts(out):
    """A self-referential judgement, for contrast: final Ekin against the run's own
    potential-energy drop + 10 x its own peak Eel + M 9.81 L (a blow-up raises this bound)."""
    import pandas as pd
    ts = pd.read_csv(os.path.join(out, "timeseries.csv"))
    m = json.load(open(os.path.join(out, "manifest.json")))
    L, mass = max(m["info"]["block_size_effective_m"]), m["info"]["total_mass_kg"]
    release = max(0.0, ts["Epot"].iloc[0] - ts["Epot"].min()) + mass * 9.81 * L
    return ts["Ekin"].iloc[-1] <= release + 10 * ts["Eel"].max() + 1e-9 * mass


def test_blow_up_is_rejected_although_it_raised_its_own_bound(tmp_path):
    # four particles on a floor; the "run" then blows up: Ekin x 1e4 each record while
    # Epot drops and Eel grows with it (what an unstable integration writes)
    pos = [(0.5, 0.0, 0.5), (1.5, 0.0, 0.5), (0.5, 0.0, 1.5), (1.5, 0.0, 1.5)]
    ep0 = 4 * M * 9.81 * 1.0
    rows = [(0.0, 0.0, 0.0, ep0), (0.1, 1e3, 1e2, ep0 - 1e2), (0.2, 1e5, 1e4, ep0 - 1e4),
            (0.3, 1e7, 1e6, ep0 - 1e6)]
    out = str(tmp_path / "run")
    write_run(out, pos, rows, params())
    assert self_referential_accepts(out)            # the self-referential bound grew with the blow-up
    ok, why = sj.judge(out)
    assert not ok and "budget" in why, why
    a = sj.assess(out)
    # fixed budget: each particle may fall to the floor (z = 0): M g (0.5 + 0.5 + 1.5 + 1.5)
    assert math.isclose(a["budget"]["total"], M * 9.81 * 4.0, rel_tol=1e-12)
    assert a["ratio"] > 100


def test_budget_of_one_particle_uses_the_manifest_g(tmp_path):
    g, h, v0 = 3.71, 7.0, 2.0
    pos, mass, rad = np.array([[0.0, 0.0, h]]), np.array([M]), np.array([R])
    ek0 = 0.5 * M * v0 ** 2
    # on a floor: it can fall to the floor's top, its own bottom at t = 0 (height r below its centre)
    prm = params(g=g)
    lo, hi = sj.judge_box(pos, rad, prm, L=1.0)
    assert lo[2] == h - R and hi[2] == 110.0
    b = sj.energy_budget(pos, mass, rad, prm, lo, hi, ekin0=ek0)
    assert math.isclose(b["total"], M * g * R + ek0, rel_tol=1e-12)
    # no floor: down to the judged box's bottom, 10 L + 100 m below the origin
    prm = params(g=g, floor="none")
    lo, hi = sj.judge_box(pos, rad, prm, L=1.0)
    b = sj.energy_budget(pos, mass, rad, prm, lo, hi, vel0=[[v0, 0.0, 0.0]])
    assert math.isclose(b["total"], M * g * (h + 110.0) + ek0, rel_tol=1e-12)
    # tilted gravity on a floor: down the slope to the box's +x side as well
    prm = params(g=g, tilt=0.3, floor="frictionless")
    lo, hi = sj.judge_box(pos, rad, prm, L=1.0)
    b = sj.energy_budget(pos, mass, rad, prm, lo, hi)
    assert math.isclose(b["total"], M * g * (math.sin(0.3) * 110.0 + math.cos(0.3) * R), rel_tol=1e-12)
    # the same through a run folder: a particle at rest that bounces to its full fall energy passes,
    # one with twice that does not (the self-referential judgement takes g = 9.81 and accepts both)
    for factor, expect in ((1.0, True), (2.0, False)):
        out = str(tmp_path / f"run{factor:g}")
        ep0 = M * g * h
        write_run(out, [(0.0, 0.0, h)], [(0.0, 0.0, 0.0, ep0), (0.1, factor * M * g * R, 0.0, ep0 - M * g * R)],
                  params(g=g), L=1.0)
        assert sj.judge(out)[0] is expect
        assert self_referential_accepts(out)


def test_buoyancy_budget():
    g, rho_w, level = 9.81, 1028.0, 20.0
    # a particle denser than water, deep under: it sinks to the box bottom against buoyancy
    rho = 3000.0
    pos, mass, rad = np.array([[0.0, 0.0, 5.0]]), np.array([M]), np.array([R])
    prm = params(floor="none", water=True, rho=rho)
    lo, hi = sj.judge_box(pos, rad, prm, L=1.0)
    b = sj.energy_budget(pos, mass, rad, prm, lo, hi)
    assert math.isclose(b["potential"], (M - rho_w * M / rho) * g * (5.0 + 110.0), rel_tol=1e-9)
    # ice deep under: it rises to float; against the minimum of gravity + buoyancy on a fine grid,
    # with the submerged fraction of engines/yade/water.py integrated numerically
    rho = 917.0
    V = M / rho
    z = np.linspace(level - 3 * R, level + 3 * R, 600001)
    h = np.clip(level - (z - R), 0.0, 2 * R)
    f = h * h * (3 * R - h) / (4 * R ** 3)
    work_up = np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(z))])   # int_z0^z f
    U = M * g * z - rho_w * g * V * work_up
    z0 = level - 3 * R
    prm = params(floor="none", water=True, rho=rho)
    b = sj.energy_budget(np.array([[0.0, 0.0, z0]]), mass, rad, prm, lo, hi)
    assert math.isclose(b["potential"], U[0] - U.min(), rel_tol=1e-6)
    assert b["potential"] < rho_w * g * V * (level + R - lo[2])      # the plain bound it stays under


def test_missing_t0_snapshot_cannot_be_judged(tmp_path):
    out = str(tmp_path / "run")
    write_run(out, [(0.0, 0.0, 0.5)], [(0.0, 0.0, 0.0, 0.0), (0.1, 0.0, 0.0, 0.0)], params(), L=1.0)
    idx = os.path.join(out, "snapshots", "snapshots.csv")
    lines = open(idx).read().splitlines()
    open(idx, "w").write("\n".join([lines[0], lines[2]]) + "\n")
    ok, why = sj.judge(out)
    assert not ok and why.startswith("cannot judge")


def test_particle_leaving_the_box_or_sinking_through_the_floor(tmp_path):
    rows = [(0.0, 0.0, 0.0, 0.0), (0.1, 0.0, 0.0, 0.0)]
    out = str(tmp_path / "far")
    write_run(out, [(0.0, 0.0, 0.5)], rows, params(), L=1.0, final_pos=[(111.0, 0.0, 0.5)])
    assert not sj.judge(out)[0]
    out = str(tmp_path / "under")
    write_run(out, [(0.0, 0.0, 0.5)], rows, params(), L=1.0, final_pos=[(0.0, 0.0, -0.1)])
    assert not sj.judge(out)[0]


def test_real_short_runs_are_judged_stable(scene_runner):
    r = scene_runner("block", "Lx=6", "Lz=6", "t_end=0.3", "snapshots=0,0.15", sub="block")
    assert r.rc == 0, r.stderr
    a = sj.assess(r.out)
    assert a["ok"], a["why"]
    assert a["budget"]["potential"] > 0 and a["ratio"] < 0.01
    # undamped free vibration: the kinetic energy returns to its start, the tightest case
    r = scene_runner("vibration", "Lx=6", "Lz=6", "t_end=0.05", "snapshots=0", sub="vib")
    assert r.rc == 0, r.stderr
    a = sj.assess(r.out)
    assert a["ok"], a["why"]
    assert 0.99 < a["ratio"] < 1.0 + sj.MARGIN


def test_study_refuses_a_mistyped_option_before_writing(tmp_path):
    out = tmp_path / "stab"
    for words, name in ((["jbos=1"], "jbos"), (["jobs=0"], "jobs"), (["jobs=two"], "jobs")):
        p = subprocess.run([PY, "-m", "yade_scripts.studies.stability", f"out={out}", *words], cwd=ROOT,
                           capture_output=True, text=True, timeout=60)
        assert p.returncode == 2 and p.stderr.count("\n") == 1 and f"'{name}'" in p.stderr, p.stderr
        assert not out.exists()
