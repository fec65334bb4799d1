"""Contact dashpots (dashpot=1): the paper's C' on relative normal velocities.

References: a dashpot c in parallel with every normal spring kn gives the damping
matrix C = (c/kn) K_n, so a mode of frequency omega decays with damping ratio
zeta = (c omega / 2 kn) * phi, phi <= 1 the share of the mode's strain energy held
by the normal springs (about 0.97 for the longitudinal mode of this lattice, whose
shear springs are 1/13 as stiff); pairwise equal and opposite forces keep the
total momentum.  Local damping is off in these runs.
"""

import numpy as np
import pandas as pd
from scipy.signal import find_peaks

C = 2e4


def test_dashpot_decay_rate_and_momentum(scene_runner):
    r = scene_runner("vibration", "dashpot=1", f"contact_damping={C}", "t_end=0.6", "record_every=0.0005",
                     "snapshots=[0]")
    assert r.rc == 0, r.stderr[-2000:]
    m = r.manifest
    assert m["info"]["local_damping"] == 0.0
    ts = pd.read_csv(f"{r.out}/timeseries.csv")
    t, eel = ts["t"].to_numpy(), ts["Eel"].to_numpy()
    pk, _ = find_peaks(eel)
    omega = 2 * np.pi / (2 * np.diff(t[pk]).mean())        # Eel peaks twice per period
    zeta = -np.polyfit(t[pk], np.log(eel[pk]), 1)[0] / (2 * omega)
    ratio = zeta / (C * omega / (2 * m["info"]["micro"]["kn"]))
    assert 0.85 < ratio < 1.02, ratio
    idx = pd.read_csv(f"{r.out}/snapshots/snapshots.csv")
    p0, p1 = (pd.read_csv(f"{r.out}/snapshots/{f}") for f in (idx["particles"].iloc[0], idx["particles"].iloc[-1]))
    scale = (p0["mass"] * p0["vx"].abs()).sum()
    for p in (p0, p1):
        assert abs((p["mass"] * p["vx"]).sum() - (p0["mass"] * p0["vx"]).sum()) < 1e-6 * scale


def test_no_dashpot_no_decay(scene_runner):
    r = scene_runner("vibration", "t_end=0.3", "record_every=0.0005")
    assert r.rc == 0
    ts = pd.read_csv(f"{r.out}/timeseries.csv")
    e = (ts["Ekin"] + ts["Eel"]).to_numpy()
    assert abs(e[-50:].mean() / e[:50].mean() - 1) < 0.01


def test_dashpot_tightens_the_time_step_guard(scene_runner):
    # m / (N_b c): 866 kg / (6 x 1e7 N s/m) = 1.4e-5 s, below the elastic limit (about 8e-4 s here)
    r = scene_runner("vibration", "dashpot=1", "contact_damping=1e7", "dt=3e-5", "t_end=0.001")
    assert r.rc == 2 and "dt" in r.stderr
    r = scene_runner("vibration", "dashpot=1", "contact_damping=1e7", "t_end=0.001", sub="ok")
    assert r.rc == 0
    assert r.manifest["dt_limit"] < 1.5e-5
