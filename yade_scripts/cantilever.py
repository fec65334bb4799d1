"""A bonded cantilever: clamped at x-min, a downward force on the free end.

The tip deflection (mean z-displacement of the loaded end) is compared with
Euler-Bernoulli, d = P L^3 / (3 E I), and with Timoshenko's shear-corrected value
d + P L / (kappa G A); L runs from the clamp face to the load, I = t H^3 / 12 with
the block's effective height H and thickness t (a in 2D).  No gravity.
"""
import os
import sys
os.environ["OPENBLAS_NUM_THREADS"] = "1"  # before numpy: the eigensolver for dt must not depend on the caller's threads

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[0]))))
from engines.model import strain  # noqa: E402
from engines.run import params, scene  # noqa: E402
from engines.yade import dashpot, loading  # noqa: E402

TABLE = params.select(params.RUN + params.BLOCK + params.ICE + params.ENV + ["tip_force", "clamp"],
                      Lx=32.0, Lz=6.0, Ly=4.0, floor="none", g=0.0, t_end=1.5, local_damping=0.7)


def build(sim):
    v, O, pk = sim.vals, sim.O, sim.setup.packing
    x = pk.pos[:, 0]
    clamped = np.where(x < x.min() + v["clamp"])[0]
    loading.block_dofs(O, clamped, "xyzXYZ", pk.dim)
    tip = strain.face(pk.pos, pk.a, "right")
    loading.set_perm_force(O, tip, (0, 0, -v["tip_force"]))
    sim.runner.open_work = True     # the tip load does work (the guard's energy accounting is open)
    # clamp face: mean of the outermost clamped particle of each row
    rows = np.round(pk.pos[clamped][:, 1:] / (0.25 * pk.a)).astype(int)
    faces = {}
    for k, r in zip(clamped, map(tuple, rows)):
        faces[r] = max(faces.get(r, -np.inf), x[k])
    sim.x_clamp = float(np.mean(list(faces.values()))) + 0.5 * pk.a
    sim.tip, sim.pos0 = tip, pk.pos.copy()


def engines(sim):
    """YADE's engine list, in the order it runs every step."""
    b = sim.block                # the block's engines (engines/yade/block.py)
    return [
        b.resetter,              # ForceResetter
        b.collider,              # InsertionSortCollider: spheres and floor boxes
        b.interactions,          # InteractionLoop: cohesive-frictional beams, contacts
        dashpot.engine(sim),     # PyRunner: C' on relative velocities (None unless dashpot=1), before the integrator
        b.newton,                # NewtonIntegrator: leapfrog, gravity, local damping
    ]


def summarize(sim):
    v, pk, r = sim.vals, sim.setup.packing, sim.runner
    pos = r.positions()
    d = -float((pos[sim.tip, 2] - sim.pos0[sim.tip, 2]).mean())
    L = float(sim.pos0[sim.tip, 0].mean()) - sim.x_clamp
    t, H = pk.size[1], pk.size[2]
    E, P = v["E"], v["tip_force"]
    I = t * H ** 3 / 12.0
    d_eb = P * L ** 3 / (3 * E * I)
    nu = sim.setup.micro.lattice_poisson["nu_xz"]
    G = E / (2 * (1 + nu))
    d_tim = d_eb + P * L / (5.0 / 6.0 * G * t * H)
    r.summary.update(tip_deflection_m=d, length_m=L, x_clamp_m=sim.x_clamp, height_m=H, thickness_m=t, I_m4=I,
                     euler_bernoulli_m=d_eb, timoshenko_m=d_tim, rel_error_eb=d / d_eb - 1.0,
                     rel_error_timoshenko=d / d_tim - 1.0, Ekin_final_J=r.last_row["Ekin"],
                     bonds_broken=r.info["bonds_initial"] - r.last_row["bonds"])


if __name__ == "__main__":
    scene.main("cantilever", TABLE, engines, build=build, summarize=summarize)
