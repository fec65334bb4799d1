"""The settled start (``fracture_start``, engines/yade/fracture_start.py) on a small calving block.

Physics from outside the code: a 12 m block of rho = 1000 kg/m^3 and E = 1e9 Pa in 1 m of water,
stress-free at t = 0 (prestress=none), is compressed at its base by rho g H / E = 1.2e-4 once it has
settled; the lateral (Poisson) stretch of that static load, nu rho g H / E = 3.5e-5 at nu = 0.3,
already exceeds the bond strain eps_c = 3e-5, so even the settled block must crack.  With fracture
live from t = 0 (the control run) bonds break early; with fracture_start = 0.6 s no bond may break
before 0.6 s, however loaded, and bonds break after it.  A run stopped before the release
and extended with restart=1 must give the uninterrupted run's timeseries byte for byte: the held
strengths travel in the checkpoint.
"""
import signal

import pandas as pd
import pytest

from conftest import run_scene

T0 = 0.6
WORDS = ["Lx=12", "Lz=12", "water_level=1", "rho=1000", "eps_c=3e-5", "prestress=none",
         "shear_strength_ratio=0.35", "local_damping=0.1", "record_every=0.02", "snapshots=[0.5]",
         "early_time=0.5",
         # the engine of YADE's rule (HiDEM's: test_bending_fracture), on the lattice it was measured on: at porosity
         # 0.1 the bonds broken at start make contacts from t = 0, and a resumed run differs in its last bits sooner
         "fracture_rule=yade", "dashpot=0", "porosity=0.01", "E=1e9"]


def broken(r):
    ts = pd.read_csv(r.path("timeseries.csv"))
    return ts["t"].to_numpy(), r.manifest["info"]["bonds_initial"] - ts["bonds"].to_numpy()


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("fracture_start")
    live = run_scene("calving", base / "live", *WORDS, "t_end=1.2")
    settled = run_scene("calving", base / "settled", *WORDS, "t_end=1.2", f"fracture_start={T0}")
    for r in (live, settled):
        assert r.rc == 0, r.stderr[-2000:]
    return live, settled


def test_load_exceeds_strength_when_fracture_is_live(runs):
    live, _ = runs
    assert 0.3 * 1000 * 9.81 * (12 - 1) / 1e9 > 3e-5   # nu rho g H / E against eps_c: the static load breaks bonds
    t, b = broken(live)
    assert b[t < T0].max() > 0                         # so the live block cracks before T0
    assert "fracture_start" not in live.manifest["info"]    # and has no settled-start engine
    assert "fracture_start_s" not in live.summary


def test_no_bond_breaks_before_fracture_start(runs):
    _, settled = runs
    t, b = broken(settled)
    assert (b[t < T0 - 1e-9] == 0).all()
    assert b[-1] > 0                                   # the real strengths are back: the settled block cracks
    assert settled.summary["first_fracture_s"] >= T0
    info = settled.manifest["info"]["fracture_start"]
    assert info["bonds_held"] == info["bonds_released"] == settled.manifest["info"]["bonds_initial"]
    assert info["released_at_s"] == pytest.approx(T0, abs=2 * settled.manifest["info"]["dt_limit"])
    # the snapshot before the release has every bond intact
    snaps = pd.read_csv(settled.path("snapshots/snapshots.csv"))
    row = snaps.iloc[(snaps["t"] - 0.5).abs().argmin()]
    bonds = pd.read_csv(settled.path("snapshots/" + row["bonds"]))
    assert len(bonds) == settled.manifest["info"]["bonds_initial"]


def test_restart_before_release_carries_the_strengths(runs, tmp_path):
    """Killed (SIGKILL) right after its checkpoint at 0.4 s, before the release, and resumed: the
    uninterrupted run's timeseries, byte for byte, through the release and 0.1 s beyond, and
    bonds broken after it (with the held strengths lost, none could break).  (Later rows may
    differ: a resumed calving run is not bit-identical once broken pieces make new contacts,
    fracture_start = 0 alike -- measured; the restart guarantee is tested on block.py.)"""
    out = tmp_path / "resumed"
    ck = ["t_end=1.2", f"fracture_start={T0}", "checkpoint_every=0.4"]
    ref = run_scene("calving", tmp_path / "ref", *WORDS, *ck)
    killed = run_scene("calving", out, *WORDS, *ck, env={"GLACIER_KILL_AT": "committed:1"})
    assert killed.rc == -signal.SIGKILL, killed.stderr[-2000:]
    again = run_scene("calving", out, *WORDS, *ck, "restart=1")
    assert ref.rc == 0 and again.rc == 0, again.stderr[-2000:]
    rows = [r.read("timeseries.csv").decode().splitlines() for r in (ref, again)]
    early = [k for k, ln in enumerate(rows[0][1:], start=1) if float(ln.split(",")[0]) < T0 + 0.1]
    assert len(early) > 30 and [rows[1][k] for k in early] == [rows[0][k] for k in early]
    t, b = broken(again)
    assert (b[t < T0 - 1e-9] == 0).all() and b[-1] > 0
    info = again.manifest["info"]["fracture_start"]
    assert info["bonds_released"] == info["bonds_held"] == again.manifest["info"]["bonds_initial"]
