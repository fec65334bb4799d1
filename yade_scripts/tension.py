"""Uniaxial tension of a bonded bar along x: Young's modulus, Poisson ratio, failure.

load=static: the right face carries sigma = E*load_strain (permanent forces), the
left face is held in x; local damping takes the bar to rest; the modulus is sigma
over the strain of the middle third (least squares on displacements).
load=pull: both faces held in x and moved apart with the velocity of a uniform
strain rate (so the first bonds are not overstrained); the failure strain is the
grip strain at peak force, fragments are counted.
"""
import os
import sys
os.environ["OPENBLAS_NUM_THREADS"] = "1"  # before numpy: the eigensolver for dt must not depend on the caller's threads

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[0]))))
from engines.model import strain  # noqa: E402
from engines.run import params, scene  # noqa: E402
from engines.yade import dashpot, loading  # noqa: E402

TABLE = params.select(params.RUN + params.BLOCK + params.ICE + params.ENV + ["load", "load_strain", "strain_rate"],
                      Lx=20.0, Lz=8.0, Ly=6.0, floor="none", g=0.0, t_end=0.5, local_damping=0.7)


def build(sim):
    v, O, pk = sim.vals, sim.O, sim.setup.packing
    sim.pos0 = pk.pos.copy()
    left, right = strain.face(pk.pos, pk.a, "left"), strain.face(pk.pos, pk.a, "right")
    loading.block_dofs(O, left, "x", pk.dim)
    for i, d in strain.transverse_anchor(pk.pos, left, pk.dim):
        loading.block_dofs(O, [i], d, pk.dim)
    area = pk.size[1] * pk.size[2]
    sim.runner.open_work = True     # the load or the grips do work (the guard's energy accounting is open)
    L0 = float(pk.pos[right, 0].mean() - pk.pos[left, 0].mean())
    sim.area, sim.L0, sim.left, sim.right = area, L0, left, right
    if v["load"] == "static":
        sim.stress = v["E"] * v["load_strain"]
        loading.set_perm_force(O, right, (sim.stress * area, 0, 0))
    else:
        loading.block_dofs(O, right, "x", pk.dim)
        xc = 0.5 * (pk.pos[:, 0].min() + pk.pos[:, 0].max())
        loading.affine_grip_velocity(O, pk.pos, left, v["strain_rate"], xc)
        loading.affine_grip_velocity(O, pk.pos, right, v["strain_rate"], xc)

        def measure():
            x = sim.runner.positions()[:, 0]
            eps = (x[right].mean() - x[left].mean()) / L0 - 1.0
            return {"grip_strain": eps, "stress": -loading.face_force(O, right) / area}
        sim.runner.measures.append(measure)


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
    s = r.summary
    s["E_target_Pa"] = v["E"]
    if v["load"] == "static":
        st = strain.strains(sim.pos0, r.positions(), pk.dim)
        E = sim.stress / st["eps_x"]
        s.update(stress_Pa=sim.stress, E_measured_Pa=E, E_rel_error=E / v["E"] - 1.0,
                 nu_xz=-st["eps_z"] / st["eps_x"], Ekin_final_J=r.last_row["Ekin"], **st)
        if pk.dim == 3:
            s["nu_xy"] = -st["eps_y"] / st["eps_x"]
        s["nu_lattice_predicted"] = sim.setup.micro.lattice_poisson
    else:
        import pandas as pd
        ts = pd.read_csv(os.path.join(r.out, "timeseries.csv"))
        k = int(ts["stress"].idxmax())
        broken = ts[ts["fragments"] > 1]
        s.update(eps_c_target=v["eps_c"], strain_at_peak=float(ts["grip_strain"][k]),
                 peak_stress_Pa=float(ts["stress"][k]), fragments_at_peak=int(ts["fragments"][k]),
                 first_fragmentation_strain=float(broken["grip_strain"].iloc[0]) if len(broken) else None,
                 fragments_final=int(ts["fragments"].iloc[-1]), bonds_final=int(ts["bonds"].iloc[-1]),
                 eps_fail_rel_error=float(ts["grip_strain"][k]) / v["eps_c"] - 1.0)


if __name__ == "__main__":
    scene.main("tension", TABLE, engines, build=build, summarize=summarize)
