"""The calving scene end to end on a small block, and the Fig. 2 / Fig. 3A pipeline.

A 12 m block in 8 m of water with the cryostatic prestress and weak, lightly
damped bonds cracks at once (the settings of the measured runaway regime, see
README "Known limits"); the checks are outside the code's own numbers: mass is
conserved (no particle lost), the fragments partition the particles, and the
figure script writes both figures and one table row per seed and stage.
"""
import os
import subprocess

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
    rows = [ln for ln in tab.read_text().splitlines() if ln.startswith("| ") and ln[2].isdigit()]
    assert len(rows) == 4          # 2 seeds x (early, late)


def test_calving_figures_refuses_incomplete_run(tmp_path):
    p = subprocess.run([PY, os.path.join(ROOT, "analysis", "calving_figures.py"), f"fig2={tmp_path}/x.png",
                        str(tmp_path)], capture_output=True, text=True, cwd=ROOT)
    assert p.returncode != 0 and "summary.json" in p.stderr
