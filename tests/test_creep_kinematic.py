"""The kinematic creep pass (creep_read=kinematic, 2D): the forces it computes from the particles'
positions and angles against the forces YADE's own contact law computes for the same bonds, and
the creep rate it gives against the read path's."""
import os
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _block(words):
    sys.path.insert(0, ROOT)
    from engines.run import params as P
    from engines.run.setup import Setup
    from engines.yade import block, env
    table = P.select(P.RUN + P.BLOCK + P.ICE + P.ENV)
    vals, _ = P.parse(table, words)
    setup = Setup(vals)
    env.load(1)
    from yade import O
    O.reset()
    O.dt = setup.dt
    h = block.build(O, setup.packing, setup.micro, vals, setup.damping)
    block.bond(O, h, setup.packing)
    return O, setup


def _yade_fields(O, ij):
    """YADE's own overlap, |shear force|^2 and |bending moment|^2 of the bonds ij."""
    pen, fs2, mb2 = [], [], []
    for a, b in ij.tolist():
        i = O.interactions[a, b]
        pen.append(i.geom.penetrationDepth)
        fs2.append(i.phys.shearForce.squaredNorm())
        mb2.append(i.phys.moment_bending.squaredNorm())
    return np.array(pen), np.array(fs2), np.array(mb2)


@pytest.mark.parametrize("SYNC", [10 ** 6, 37])
def test_shadow_forces_equal_yades_law(tmp_path, SYNC):
    """A 10 m block under gravity on a rigid floor, shaken (random velocities and spins) and
    turned as a whole by 0.5 rad/s; creep melts bonds (their references reset) and the engine
    reads YADE only once, at its first pass.  After 4000 steps its overlaps, shear forces and
    bending moments must be YADE's (computed by the C++ law from its incremental shear and
    total-form bending) at the next step."""
    O, setup = _block(["Lx=10", "Lz=10", "floor=rigid", "seed=3"])
    from yade import PyRunner, Vector3
    from engines.yade.creep import Creep
    mp, pk = setup.micro, setup.packing
    n = pk.n
    c = Creep(O, n, pk.a, 2, 2 * mp.radius, (mp.kn, mp.ks, mp.kr, mp.ktw), 1e9, pk.cell_volume,
              A=2e-17, K=25, refreeze_rate=0.0, read="kinematic", sync=SYNC)
    O.engines = O.engines + [PyRunner(command="creep.step()", iterPeriod=25, label="creep")]
    import builtins
    builtins.creep = c
    rng = np.random.default_rng(1)
    centre = pk.pos.mean(0)
    for k in range(n):
        b = O.bodies[k]
        p = b.state.pos
        b.state.vel = Vector3(rng.normal() * 0.002 + 0.5 * (p[2] - centre[2]), 0, rng.normal() * 0.002 - 0.5 * (p[0] - centre[0]))
        b.state.angVel = Vector3(0, 0.5 + rng.normal() * 0.01, 0)
    O.run(4000, True)
    assert c.syncs == (1 if SYNC > 1000 else 5) and c.melted > 20, (c.syncs, c.melted)
    k = c._kin
    ij = k["ij"]
    import engines.model.creep as model
    from engines.yade.block import particle_positions
    pos = particle_positions(n)[:, [0, 2]]
    th = c._angles()
    dist, phi, _ = model.bond_frame_2d(ij, pos)
    us = model.shear_displacement_2d(k["us_ref"], phi, k["phi_ref"], th[ij[:, 0]], k["th1_ref"], th[ij[:, 1]],
                                     k["th2_ref"], k["r1"], k["r2"])
    bend = model.bending_angle_2d(th[ij[:, 0]], th[ij[:, 1]], k["beta_ref"])
    pen_s, fs_s, mb_s = k["r1"] + k["r2"] - dist, np.abs(mp.ks * us), np.abs(mp.kr * bend)
    O.engines = O.engines[:-1]
    O.step()                            # YADE's law at the positions the shadow saw
    pen, fs2, mb2 = _yade_fields(O, ij)
    fs, mb = np.sqrt(fs2), np.sqrt(mb2)
    print("shadow errors: overlap", np.abs(pen_s - pen).max() / pk.a, "shear", np.abs(fs_s - fs).max() / fs.max(),
          "bending", np.abs(mb_s - mb).max() / mb.max(), "melted", c.melted, "bonds", len(ij))
    assert np.abs(pen_s - pen).max() < 1e-12 * pk.a
    assert np.abs(fs_s - fs).max() < 1e-3 * fs.max(), np.abs(fs_s - fs).max() / fs.max()
    assert np.abs(mb_s - mb).max() < 1e-6 * mb.max(), np.abs(mb_s - mb).max() / mb.max()
    assert O.time > 0.5


def test_kinematic_pass_creeps_as_the_read_pass(scene_runner):
    """glen_creep (2D, 1e5 Pa) with the creep pass reading YADE's bonds and with the kinematic
    pass: the same random draws on forces that agree to 1e-5 give the same melts and strain."""
    out = {}
    for mode in ("yade", "kinematic"):
        r = scene_runner("glen_creep", "dim=2", "Lx=8", "Lz=8", "t_end=12", f"creep_read={mode}", sub=mode)
        assert r.rc == 0, r.stderr
        import pandas as pd
        ts = pd.read_csv(os.path.join(r.out, "timeseries.csv"))
        s = pd.read_json(os.path.join(r.out, "summary.json"), typ="series")
        out[mode] = (ts["eps_zz"].iloc[-1], ts["melted"].iloc[-1], s)
    (ey, my, _), (ek, mk, _) = out["yade"], out["kinematic"]
    assert my > 80
    print("melted", my, mk, "eps_zz", ey, ek)
    assert abs(mk / my - 1) < 0.02, (my, mk)
    assert abs(ek / ey - 1) < 0.02, (ey, ek)


def test_kinematic_pass_refused_in_3d(scene_runner):
    r = scene_runner("glen_creep", "dim=3", "Lx=4", "Ly=4", "Lz=4", "t_end=0.1", "creep_read=kinematic")
    assert r.rc == 2 and "creep_read" in r.stderr, r.stderr


@pytest.mark.parametrize("words", [["melt_mode=break", "refreeze_rate=20", "creep_sync=7"], ["refreeze_rate=20"]])
def test_kinematic_restart_equals_uninterrupted(scene_runner, words):
    """Broken and refreezing bonds (melt_mode=break), and relaxing ones, under the kinematic pass:
    a run restarted from its checkpoint writes the uninterrupted run's timeseries (the owned
    arrays, their reference states and the refreezing clock are saved with the checkpoint)."""
    words = ["Lx=8", "Lz=8", "creep=1", "creep_mode=raw", "A=5e-18", "melt_period=5", "record_every=0.01",
             "porosity=0.05", "creep_read=kinematic", *words]      # raw: no c is measured at porosity 0.05
    full = scene_runner("block", *words, "t_end=0.3", sub="full")
    half = scene_runner("block", *words, "t_end=0.15", sub="split")
    rest = scene_runner("block", *words, "t_end=0.3", "restart=1", sub="split")
    assert full.rc == 0 and half.rc == 0 and rest.rc == 0, rest.stderr
    creep = full.manifest["info"]["creep"]   # the engines' reports: the manifest's info
    assert creep["syncs"] > 1 and creep["melted"] > 0
    assert rest.read("timeseries.csv") == full.read("timeseries.csv")
