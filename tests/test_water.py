"""Water: Archimedes for a floating block (2D, 3D) and a bobbing particle."""
import numpy as np
import pandas as pd
import pytest
from scipy.optimize import brentq

RHO_I, RHO_W = 917.0, 1028.0


@pytest.mark.parametrize("dim,words", [(2, ["Lx=10", "Lz=10", "water_level=9.0"]),
                                       pytest.param(3, ["dim=3", "Lx=6", "Ly=6", "Lz=6", "water_level=5.3"],
                                                    marks=pytest.mark.slow)])
def test_block_floats_at_archimedes_draft(scene_runner, dim, words):
    r = scene_runner("block", "water=1", "floor=none", "local_damping=0", "t_end=30", "record_every=0.05",
                     *words)
    assert r.rc == 0, r.stderr
    s = r.summary
    assert s["draft_fraction"] == pytest.approx(RHO_I / RHO_W, rel=0.02), s
    # mass is conserved
    assert r.manifest["info"]["total_mass_kg"] == pytest.approx(
        RHO_I * np.prod(r.manifest["info"]["block_size_effective_m"]), rel=1e-9)


def test_particle_bobs_to_archimedes_depth(scene_runner):
    level = 1.0
    r = scene_runner("block", "Lx=1", "Lz=1", "water=1", "floor=none", "local_damping=0",
                     f"water_level={level}", "t_end=30", "record_every=0.02")
    assert r.rc == 0, r.stderr
    ts = pd.read_csv(r.out + "/timeseries.csv")
    rad = r.manifest["info"]["micro"]["radius"]
    # equilibrium: the submerged cap fraction of the sphere equals rho_i/rho_w
    h = brentq(lambda h: h * h * (3 * rad - h) / (4 * rad ** 3) - RHO_I / RHO_W, 0, 2 * rad)
    z_eq = level - h + rad
    z = ts["bottom"].to_numpy() + np.sqrt(3) / 4     # one row: bottom = centre - half a row spacing
    t = ts["t"].to_numpy()
    d = z - z_eq
    assert np.count_nonzero(np.diff(np.sign(d))) >= 10          # it oscillates ...
    amp = [np.ptp(d[(t >= a) & (t < a + 2)]) for a in (0, 5, 10, 20, 28)]
    assert all(b < a for a, b in zip(amp, amp[1:])), amp       # ... with decaying amplitude ...
    assert amp[-1] < 0.3 * amp[0]
    late = t >= 26
    assert abs(d[late].mean()) < 0.01 * rad                     # ... about the Archimedes depth
    # the manifest reports the engine's passes at the end: one before the first step, then one every
    # water_period steps (a PyRunner), not the build-time count
    w, m = r.manifest["info"]["water"], r.manifest
    assert w["passes"] == 1 + m["steps"] // w["K"], (w, m["steps"])


def test_water_needs_untilted_gravity(scene_runner):
    r = scene_runner("block", "water=1", "tilt=0.2")
    assert r.rc == 2 and "'tilt'" in r.stderr


def test_water_restart_equals_uninterrupted(scene_runner):
    """Permanent forces are not saved by YADE: the engine's checkpoint re-applies them."""
    words = ["Lx=6", "Lz=6", "water=1", "floor=none", "water_level=5.0", "local_damping=0", "record_every=0.01"]
    full = scene_runner("block", *words, "t_end=0.4", sub="full")
    half = scene_runner("block", *words, "t_end=0.2", sub="split")
    rest = scene_runner("block", *words, "t_end=0.4", "restart=1", sub="split")
    assert full.rc == 0 and half.rc == 0 and rest.rc == 0, rest.stderr
    assert rest.read("timeseries.csv") == full.read("timeseries.csv")
    assert rest.manifest["info"]["water"]["passes"] == full.manifest["info"]["water"]["passes"]
