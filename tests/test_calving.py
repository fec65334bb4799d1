"""The calving scene end to end on a small block, and the Fig. 2 / Fig. 3A pipeline.

A 12 m block in 8 m of water with the cryostatic prestress and weak, lightly
damped bonds cracks at once (the settings of the measured runaway regime, see
README "Known limits"); the checks are outside the code's own numbers: mass is
conserved (no particle lost, N cells of ice in every snapshot), the fragments
partition the particles, the energy grows by no more than buoyancy and the prestress
can supply, and the figure script's table counts the fragments a union-find of the
test's own finds in the same snapshots.
"""
import math
import os
import subprocess
from collections import Counter

import numpy as np
import pandas as pd
import pytest

from conftest import PY, ROOT

WORDS = ["Lx=12", "Lz=12", "water_level=8", "rho=1000", "eps_c=3e-5", "prestress=cryostatic",
         "shear_strength_ratio=0.35", "local_damping=0.03", "t_end=1.5", "early_time=0.5",
         "snapshots=[0,0.5,1.0]"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    from conftest import run_scene
    base = tmp_path_factory.mktemp("calving")
    out = []
    for seed in (1, 2):
        r = run_scene("calving", base / f"s{seed}", *WORDS, f"seed={seed}")
        assert r.rc == 0, r.stderr[-2000:]
        out.append(r)
    return out


def test_calving_conserves_mass_and_breaks(runs):
    for r in runs:
        s, m = r.summary, r.manifest
        assert m["status"] == "complete"
        assert s["bonds_broken"] > 0 and s["first_fracture_s"] < 0.5
        assert s["total_mass_kg"] == pytest.approx(s["mass_initial_kg"], rel=1e-12)
        for stage in ("early", "late"):
            sp = s["spectra"][stage]
            assert sum(sp["sizes"]) == m["info"]["particles"]     # fragments partition the block


def test_calving_seeds_differ(runs):
    assert runs[0].read("timeseries.csv") != runs[1].read("timeseries.csv")


def test_calving_figures_pipeline(runs, tmp_path):
    f2, f3, tab = tmp_path / "fig2.png", tmp_path / "fig3a.png", tmp_path / "fits.md"
    p = subprocess.run([PY, os.path.join(ROOT, "analysis", "calving_figures.py"), f"fig2={f2}", f"fig3a={f3}",
                        f"table={tab}", "times=0,1.5", *[r.out for r in runs]],
                       capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    assert f2.stat().st_size > 10000 and f3.stat().st_size > 10000
    rows = [[c.strip() for c in ln.strip("|").split("|")] for ln in tab.read_text().splitlines()
            if ln.startswith("| ") and ln[2].isdigit()]
    assert len(rows) == 4          # 2 seeds x (early, late)
    # each row's fragment count and largest fragment are those of its snapshot's bond graph,
    # counted here by a union-find of our own (not analysis/fragments.py, not scipy)
    for r, seed in zip(runs, (1, 2)):
        idx = pd.read_csv(os.path.join(r.out, "snapshots", "snapshots.csv"))
        early = idx.iloc[int(np.argmin(np.abs(idx["t"] - 0.5)))]
        for stage, snap in (("early", early), ("late", idx.iloc[-1])):
            row = next(x for x in rows if x[0] == str(seed) and x[1] == stage)
            sizes = component_sizes(r.out, snap)
            assert (int(row[4]), int(row[5])) == (len(sizes), max(sizes)), (seed, stage, row)


def component_sizes(out, snap):
    """Sizes of the connected components of a snapshot's intact-bond graph (union-find)."""
    p = pd.read_csv(os.path.join(out, "snapshots", snap["particles"]))
    b = pd.read_csv(os.path.join(out, "snapshots", snap["bonds"]))
    parent = {i: i for i in p["id"]}

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i
    for i, j in zip(b["id1"], b["id2"]):
        parent[root(i)] = root(j)
    return sorted(Counter(root(i) for i in parent).values(), reverse=True)


def test_calving_mass_fragments_and_energy_budget(runs):
    """Outside checks on the runs' snapshots:

    * mass: every snapshot holds the same particles, of total mass N rho a^3 sqrt(3)/2 (the
      ice of N hexagonal cells of the triangular lattice, one diameter wide);
    * fragments: the components of the bond graph partition the particles, and their count is
      the timeseries' at the last record;
    * energy, at every snapshot: the particles' translational kinetic energy plus the change
      of their gravitational energy (less than the mechanical energy's change: rotation and
      the elastic energy are left out) can exceed neither the work buoyancy can have done
      nor the prestress's elastic energy (every bond at most at the largest prestress force);
      drag, local damping, friction and broken bonds only dissipate.  Buoyancy is the weight
      of the displaced water, at most rho_w g V (V = m / rho) and nothing above the level, so
      along a particle's net rise it does at most rho_w g V times the part of the rise below
      level + R, and on a net descent it takes at least rho_w g V times the part of the
      descent below level - R (fully submerged there).  Measured (seed 1, t = 0.5, 1.0,
      1.5 s): -3.37e4, -1.95e5, -5.89e5 J against bounds of -1.97e4, -9.78e4, -2.75e5 J
      (drag and damping take the rest)."""
    rho, rho_w, g, level, a = 1000.0, 1028.0, 9.81, 8.0, 1.0
    for r in runs:
        idx = pd.read_csv(os.path.join(r.out, "snapshots", "snapshots.csv"))
        snaps = [pd.read_csv(os.path.join(r.out, "snapshots", f)).set_index("id") for f in idx["particles"]]
        p0 = snaps[0]
        n = len(p0)
        assert p0["mass"].sum() == pytest.approx(n * rho * a ** 3 * math.sqrt(3) / 2, rel=1e-12)
        ts = pd.read_csv(os.path.join(r.out, "timeseries.csv"))
        sizes = component_sizes(r.out, idx.iloc[-1])
        assert sum(sizes) == n and len(sizes) == ts["fragments"].iloc[-1]
        info = r.manifest["info"]
        e_pre = ts["bonds"].iloc[0] * info["prestress_bond_force_max_N"] ** 2 / (2 * info["micro"]["kn"])
        m, R, z0 = p0["mass"].to_numpy(), p0["radius"].to_numpy(), p0["z"].to_numpy()
        V = m / rho
        assert len(snaps) == 4
        for t, p in zip(idx["t"].iloc[1:], snaps[1:]):
            assert sorted(p.index) == sorted(p0.index)
            p = p.loc[p0.index]
            assert p["mass"].sum() == pytest.approx(p0["mass"].sum(), rel=1e-12)
            z1 = p["z"].to_numpy()
            lo, hi = np.minimum(z0, z1), np.maximum(z0, z1)
            below = lambda top: np.clip(np.minimum(hi, top) - lo, 0.0, None)   # noqa: E731
            w_buoy = np.where(z1 > z0, rho_w * g * V * below(level + R), -rho_w * g * V * below(level - R)).sum()
            gain = (0.5 * m * (p["vx"] ** 2 + p["vy"] ** 2 + p["vz"] ** 2)).sum() + (m * g * (z1 - z0)).sum()
            assert gain <= w_buoy + e_pre, (t, gain, w_buoy, e_pre)


def test_calving_figures_refuses_incomplete_run(tmp_path):
    p = subprocess.run([PY, os.path.join(ROOT, "analysis", "calving_figures.py"), f"fig2={tmp_path}/x.png",
                        str(tmp_path)], capture_output=True, text=True, cwd=ROOT)
    assert p.returncode != 0 and "summary.json" in p.stderr
