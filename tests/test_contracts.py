"""The run contract: bad input never runs, determinism, restart, failure marking."""
import json
import os

import numpy as np
import pandas as pd
import pytest

from engines.run import params as P

BAD = [
    (["E=-1"], "E"),
    (["E=nan"], "E"),
    (["rho=inf"], "rho"),
    (["foo=1"], "foo"),
    (["Lx=0.5"], "Lx"),
    (["dim=4"], "dim"),
    (["eps_c=abc"], "eps_c"),
    (["dt=1.0"], "dt"),
    (["floor=soft", "floor_kn=1e12"], "floor_kn"),
]


@pytest.mark.parametrize("words,name", BAD)
def test_bad_input_refused(scene_runner, words, name):
    r = scene_runner("block", *words)
    assert r.rc == 2, r.stderr
    lines = [ln for ln in r.stderr.strip().splitlines() if not ln.startswith("Using python")]
    assert len(lines) == 1 and f"'{name}'" in lines[0], r.stderr
    man = os.path.join(r.out, "manifest.json")
    assert not os.path.exists(man) or json.load(open(man))["status"] != "complete"


def run_small(scene_runner, sub, *extra):
    return scene_runner("block", "Lx=6", "Lz=6", "t_end=0.3", "record_every=0.01", "snapshots=[0.1]",
                        "porosity=0.1", *extra, sub=sub)


def test_seeded_runs_bitwise_identical(scene_runner):
    a = run_small(scene_runner, "a")
    b = run_small(scene_runner, "b")
    assert a.rc == 0 and b.rc == 0
    for f in ["timeseries.csv", "snapshots/0000_particles.csv", "snapshots/0000_bonds.csv",
              "snapshots/0001_particles.csv", "snapshots/0001_bonds.csv"]:
        assert a.read(f) == b.read(f), f
    c = run_small(scene_runner, "c", "seed=2")
    assert c.read("snapshots/0000_bonds.csv") != a.read("snapshots/0000_bonds.csv")


def test_restart_equals_uninterrupted(scene_runner):
    full = scene_runner("block", "Lx=6", "Lz=6", "t_end=0.4", "record_every=0.01", "tilt=0.3",
                        "floor=frictionless", sub="full")
    assert full.rc == 0, full.stderr
    half = scene_runner("block", "Lx=6", "Lz=6", "t_end=0.2", "record_every=0.01", "tilt=0.3",
                        "floor=frictionless", sub="split")
    assert half.rc == 0, half.stderr
    rest = scene_runner("block", "Lx=6", "Lz=6", "t_end=0.4", "record_every=0.01", "tilt=0.3",
                        "floor=frictionless", "restart=1", sub="split")
    assert rest.rc == 0, rest.stderr
    assert rest.manifest["status"] == "complete"
    assert rest.read("timeseries.csv") == full.read("timeseries.csv")
    idx = pd.read_csv(rest.out + "/snapshots/snapshots.csv")
    assert rest.read("snapshots/" + idx["particles"].iloc[-1]) == full.read("snapshots/0000_particles.csv")
    # a restart that changes the physics is refused
    bad = scene_runner("block", "Lx=6", "Lz=6", "t_end=0.6", "E=2e9", "restart=1", "tilt=0.3",
                       "floor=frictionless", "record_every=0.01", sub="split")
    assert bad.rc == 2 and "'E'" in bad.stderr


def test_unstable_run_is_stopped_and_marked(scene_runner):
    ok = scene_runner("block", "Lx=6", "Lz=6", "t_end=0.01", sub="probe")
    limit = ok.manifest["dt_limit"]
    r = scene_runner("block", "Lx=6", "Lz=6", "t_end=1", f"dt={2.0 * limit}", "allow_unstable_dt=1",
                     "local_damping=0")
    assert r.rc == 3, r.stderr
    assert "unstable" in r.stderr
    m = r.manifest
    assert m["status"] == "failed" and m["reason"]
    for root, _, files in os.walk(r.out):
        for f in files:
            if f.endswith(".csv"):
                text = open(os.path.join(root, f)).read().lower()
                assert "nan" not in text and "inf" not in text, f


def test_dt_guard_matches_measured_limit(scene_runner):
    """The guard's limit is conservative by less than a factor 1.5: a run at 1.2x
    the limit stays stable, one at 1.5x does not (2D block on a rigid floor)."""
    probe = scene_runner("block", "Lx=6", "Lz=6", "t_end=0.01", sub="probe")
    limit = probe.manifest["dt_limit"]
    stable = scene_runner("block", "Lx=6", "Lz=6", "t_end=1", f"dt={1.2 * limit}", "allow_unstable_dt=1",
                          "local_damping=0", sub="s")
    assert stable.rc == 0, stable.stderr
    unstable = scene_runner("block", "Lx=6", "Lz=6", "t_end=1", f"dt={1.5 * limit}", "allow_unstable_dt=1",
                            "local_damping=0", sub="u")
    assert unstable.rc == 3


def test_manifest_contract(scene_runner):
    r = scene_runner("block", "Lx=4", "Lz=4", "t_end=0.05", "vtk=1")
    m = r.manifest
    assert m["status"] == "complete"
    for k in ["scene", "parameters", "seed", "yade_version", "git_revision", "dt", "dt_limit", "steps",
              "t_sim", "wall_s"]:
        assert k in m
    assert m["parameters"]["E"] == {"value": 1e9, "unit": "Pa", "given": False}
    ts = pd.read_csv(r.out + "/timeseries.csv")
    assert {"t", "Ekin", "bonds"} <= set(ts.columns)
    p = pd.read_csv(r.out + "/snapshots/0000_particles.csv")
    assert list(p.columns) == ["id", "x", "y", "z", "radius", "mass", "vx", "vy", "vz"]
    assert list(pd.read_csv(r.out + "/snapshots/0000_bonds.csv").columns) == ["id1", "id2"]
    assert any(f.endswith(".vtk") for f in os.listdir(r.out + "/snapshots"))


# ---------------------------------------------------------------- no YADE below
def test_batch_table_line(tmp_path, monkeypatch):
    t = tmp_path / "x.table"
    t.write_text("# comment\nE  rho  !OMP_NUM_THREADS description\n2e9 900 1 first\n3e9 1000 1 second\n")
    monkeypatch.setenv("YADE_BATCH", f"{t}:4")
    table = P.select(["E", "rho"])
    vals, given = P.parse(table)
    assert vals == {"E": 3e9, "rho": 1000.0} and given == {"E", "rho"}


def test_param_types_and_ranges():
    table = P.select(["E", "dim", "snapshots", "vtk"])
    vals, _ = P.parse(table, ["E=2e9", "dim=3", "snapshots=[1,2.5]", "vtk=true"])
    assert vals == {"E": 2e9, "dim": 3, "snapshots": [1.0, 2.5], "vtk": True}
    for bad in (["dim=2.5"], ["E=0"], ["snapshots=[1,nan]"], ["vtk=2"]):
        with pytest.raises(P.ParamError):
            P.parse(table, bad)


def test_domain_has_no_free_fall_allowance_on_a_floor():
    """A long run on a floor keeps a tight domain and energy bound (a free-fall
    allowance of g t^2/2 would let an exploding run of an hour pass as complete)."""
    from engines.run.setup import Setup
    table = P.select(P.RUN + P.BLOCK + P.ICE + P.ENV + ["water"] + P.WATER)
    vals, _ = P.parse(table, ["t_end=2000", "Lx=6", "Lz=6"])
    lo, hi, extent = Setup(vals).domain()
    assert extent < 100 and lo[2] > -3.0
    vals, _ = P.parse(table, ["t_end=10", "Lx=6", "Lz=6", "floor=none"])
    lo, hi, extent = Setup(vals).domain()
    assert lo[2] < -0.5 * 9.81 * 10 ** 2


def test_domain_reaches_the_end_of_a_slope_bed():
    """Slope debris runs out over the bed: a 3 km bed keeps it inside the domain (with only
    the block's 5 sizes, 30 s runs were stopped as unstable at 26.8 s)."""
    from engines.run.setup import Setup
    table = P.select(P.RUN + P.BLOCK + P.ICE + P.ENV + ["bed_length"])
    for bed, reach in ((3000.0, 3000.0), (100.0, 5 * 20.0)):
        vals, _ = P.parse(table, ["Lx=20", "Lz=10", "a=2", f"bed_length={bed}"])
        setup = Setup(vals)
        lo, hi, _ = setup.domain()
        assert hi[0] >= setup.packing.pos[:, 0].min() + reach


def test_time_step_does_not_depend_on_the_callers_threads(tmp_path):
    """The stable dt comes from an eigensolver whose last bits depended on how many threads
    OpenBLAS used (OMP_NUM_THREADS at numpy's import): one ulp of dt sent a creeping slope to
    21 instead of 29 fractures.  The scenes pin OpenBLAS to one thread before numpy loads."""
    import subprocess
    from conftest import PY, ROOT
    dts = []
    for omp in ("1", "2"):
        out = tmp_path / f"omp{omp}"
        env = dict(os.environ, CI="1", OMP_NUM_THREADS=omp)
        p = subprocess.run([PY, os.path.join(ROOT, "yade_scripts", "block.py"), f"out={out}", "Lx=6", "Lz=4",
                            "t_end=0.001"], capture_output=True, text=True, env=env, timeout=300)
        assert p.returncode == 0, p.stderr
        with open(out / "manifest.json") as f:
            dts.append(json.load(f)["info"]["dt_limit"])
    assert dts[0] == dts[1]


def test_crashed_run_is_marked_failed(tmp_path):
    """An exception inside the loop (a bug, not an instability) still marks the run failed."""
    import subprocess
    from conftest import PY, ROOT
    out = tmp_path / "crash"
    p = subprocess.run([PY, os.path.join(ROOT, "tests", "crash_scene.py"), f"out={out}"], capture_output=True,
                       text=True, timeout=300, env=dict(os.environ, CI="1", OMP_NUM_THREADS="1"), cwd=ROOT)
    assert p.returncode != 0
    assert "deliberate failure" in p.stderr
    m = json.load(open(out / "manifest.json"))
    assert m["status"] == "failed" and "RuntimeError" in m["reason"], m
    assert not (out / "summary.json").exists()


def test_guard_stops_a_3d_blow_up_within_the_energy_available(scene_runner):
    """The 3D cube at 1.5x the dt limit, undamped, breaks every bond in 0.05 s and ends with 1.32x
    the kinetic energy it could have (the stability judge's budget; make stability called it MISSED
    under the old bound, 2 M g x domain height + 10x the bond energy).  Without open external work
    the guard bounds it by the energy available at t = 0 (guard.available_energy) and stops it."""
    probe = scene_runner("block", "dim=3", "Lx=4", "Ly=4", "Lz=4", "t_end=0.001", sub="probe")
    limit = probe.manifest["dt_limit"]
    r = scene_runner("block", "dim=3", "Lx=4", "Ly=4", "Lz=4", "t_end=1.0", f"dt={1.5 * limit}",
                     "allow_unstable_dt=1", "local_damping=0", sub="u")
    assert r.rc == 3, r.stderr[-2000:]
    assert "exceeds the bound" in r.stderr
    assert r.manifest["info"]["energy_bound_rule"] == "available"
    ok = scene_runner("block", "dim=3", "Lx=4", "Ly=4", "Lz=4", "t_end=0.3", f"dt={1.2 * limit}",
                      "allow_unstable_dt=1", "local_damping=0", sub="s")
    assert ok.rc == 0, ok.stderr[-2000:]


def test_available_energy_is_the_potential_drop_to_the_box_floor():
    from engines.run.guard import AVAILABLE_MARGIN, available_energy
    m, g, h = np.array([2.0, 3.0]), 9.81, np.array([5.0, 1.0])
    pos = np.column_stack([np.zeros(2), np.zeros(2), h])
    e = available_energy(0.0, 0.0, 0.0, m, pos, (0, 0, -g), (-10, -1, 0), (10, 1, 20))
    assert e == pytest.approx((1 + AVAILABLE_MARGIN) * g * (m * h).sum(), rel=1e-12)
    # gravity tilted along +x: the low corner is the box's downslope end
    e = available_energy(1.0, 2.0, 0.5, m, pos, (3.0, 0, -g), (-10, -1, 0), (10, 1, 20), extra=4.0)
    assert e == pytest.approx((1 + AVAILABLE_MARGIN) * (7.5 + g * (m * h).sum() + 3.0 * 10 * m.sum()), rel=1e-12)


def test_a_block_failing_under_its_dead_load_is_not_called_unstable(scene_runner):
    """A soft block (E = 1e8 Pa, strength E eps_c = 3e4 Pa) under a 3e5 Pa dead load fractures and
    collapses: its kinetic energy comes from the load's work, which the guard's bound did not count,
    and it was stopped as unstable at t = 0.54 s (4.2e5 J over a 4.14e5 J bound).  glen_creep now
    declares the most work its loads can do inside the domain, so the physical failure runs on."""
    r = scene_runner("glen_creep", "dim=2", "Lx=16", "Lz=16", "stress=3e5", "A=8e-20", "E=1e8", "t_end=0.7",
                     "melt_period=20")
    assert r.rc == 0, r.stderr[-2000:]
    assert r.summary["bonds_mean_second_half"] < 0.8 * r.summary["bonds_initial"]   # measured 495 of 797
