"""The paper's Figs. 5-7: a 200 m x 50 m ice block on an 18 deg (pi/10) slope.

Slope frame: gravity tilted by ``tilt`` from -z towards +x over a horizontal bed,
+x downslope.  The bed (engines/yade/bed.py) is frictionless (``floor_friction``, 0)
except on anchors (``anchor_friction``, high): the top ``anchor_top`` metres of the
base, and ``anchor_fraction`` of the lower base in ``anchor_count`` equal patches
(the one swept parameter, data/slope_anchors.table), plus any ``anchors`` intervals.
The upper vertical edge carries the overburden of an upstream slab of the same
thickness, rho g cos(tilt) depth (permanent forces).  Creep on, A = 5e-19 (about
1e5 x real ice): physical time = simulated time x A / A_phys.  Damping: YADE local
damping derived from the paper's C' = 1e5 N s/m as in every other scene
(``local_damping=-1``: D = 0.044 at a = 2.5 m, 0.27 at a = 1 m); ``dashpot=1`` applies C'
on relative velocities instead (paper Eq. 1).

summary.json: centre-of-mass velocity (simulated m/s and physical m/day), the
run's class (surging / quiescent / switched, switch time; analysis/slope_classify.py)
from the slide ratio of its largest intact piece, v_L / (g sin(tilt) t), and
(``classification_mobile``) from the mass fraction moving faster than ``surge_speed``,
the early acceleration of the centre of mass (before the first bond breaks), the
overburden totals, and the fragment-size spectrum of the final state with power-law
fits.  timeseries.csv: ``viscous`` counts the particles with a broken bond (against
the full lattice), ``v_largest`` and ``n_largest`` the largest piece's speed and size.
"""
import os
import sys
os.environ["OPENBLAS_NUM_THREADS"] = "1"  # before numpy: the eigensolver for dt must not depend on the caller's threads

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[0]))))
from engines.model import bed as bed_model, graph, lattice  # noqa: E402
from engines.run import checks, params, scene  # noqa: E402
from engines.yade import bed, creep, dashpot  # noqa: E402

TABLE = params.select(params.RUN + params.BLOCK + params.ICE + params.ENV + ["creep"] + params.CREEP + params.SLOPE,
                      Lx=200.0, Lz=50.0, a=2.5, t_end=15.0, tilt=0.3141592653589793, floor="rigid",
                      floor_friction=0.0, creep=True, A=5e-19, record_every=0.1, porosity=0.01)
SECONDS_PER_DAY = 86400.0


def block_length(v):
    return lattice.lattice_counts((v["Lx"], v["Ly"], v["Lz"]), v["a"], v["dim"])[0] * v["a"]


def check(v):
    """Bed consistency, checked with every other input before anything is written."""
    checks.check_bed(v, block_length(v))


def build(sim):
    v, pk, r = sim.vals, sim.setup.packing, sim.runner
    L = block_length(v)
    if "snapshots" not in r.given:
        v["snapshots"] = [0.0] + [f * v["t_end"] for f in (0.25, 0.5, 0.75)]
    anchors = bed_model.anchor_intervals(L, v["anchor_top"], v["anchor_fraction"], v["anchor_count"], v["anchors"])
    r.info["anchors_m"] = anchors
    r.info["anchored_length_m"] = float(sum(min(b, L) - max(a, 0.0) for a, b in anchors if b > 0 and a < L))
    if not sim.resumed:
        r.info["bed_tiles"] = bed.install_bed(sim, anchors)
    if v["overburden"] > 0:
        bed.install_overburden(sim, v["overburden"])
    n = pk.n
    deg0 = np.bincount(pk.bonds.ravel(), minlength=n)
    mass = r.mass
    M = mass.sum()
    O = sim.O

    def measure():
        pos = r.positions()
        vel = np.array([(u[0], u[1], u[2]) for u in (O.bodies[i].state.vel for i in range(n))])   # (4x faster than tuple(u))
        mom = (mass[:, None] * vel).sum(0)     # sums, not BLAS: the same bits on every CPU
        fast = float(mass[np.linalg.norm(vel, axis=1) > v["surge_speed"]].sum() / M)
        bonds = r.bond_scan()[0]
        deg = np.bincount(bonds.ravel(), minlength=n)
        labels, sizes = graph.components(n, bonds)
        big = labels == int(np.argmax(sizes))          # the largest intact piece: the block, not its debris
        v_big = float((mass[big] * vel[big, 0]).sum() / mass[big].sum())
        return {"x_com": float((mass * pos[:, 0]).sum() / M), "z_com": float((mass * pos[:, 2]).sum() / M),
                "vx_com": float(mom[0] / M), "vz_com": float(mom[2] / M),
                "viscous": int(np.count_nonzero(deg < deg0)), "mobile": fast,
                "v_largest": v_big, "n_largest": int(sizes.max())}
    r.measures.append(measure)


def engines(sim):
    """YADE's engine list, in the order it runs every step."""
    b = sim.block                # the block's engines (engines/yade/block.py)
    return [
        b.resetter,              # ForceResetter
        b.collider,              # InsertionSortCollider: spheres and floor boxes
        b.interactions,          # InteractionLoop: cohesive-frictional beams, contacts
        dashpot.engine(sim),     # PyRunner: C' on relative velocities (None unless dashpot=1), before the integrator
        b.newton,                # NewtonIntegrator: leapfrog, gravity, local damping
        creep.engine(sim) if sim.vals["creep"] else None,   # PyRunner every melt_period steps: Glen creep
    ]


def summarize(sim):
    import pandas as pd
    from analysis import slope_classify
    r, v, pk = sim.runner, sim.vals, sim.setup.packing
    ts = pd.read_csv(os.path.join(r.out, "timeseries.csv"))
    t, ek = ts["t"].to_numpy(), ts["Ekin"].to_numpy()
    M = float(r.mass.sum())
    scale = v["A"] / v["A_phys"]
    s = r.summary
    # centre-of-mass velocity: final and over the last tenth of the run
    late = t >= 0.9 * t[-1]
    vx_end, vx_late = float(ts["vx_com"].iloc[-1]), float(ts["vx_com"][late].mean())
    s["com_velocity"] = {"final_sim_m_per_s": vx_end, "last_tenth_sim_m_per_s": vx_late,
                         "final_m_per_day": vx_end * SECONDS_PER_DAY / scale,
                         "last_tenth_m_per_day": vx_late * SECONDS_PER_DAY / scale,
                         "max_sim_m_per_s": float(ts["vx_com"].max()),
                         "displacement_m": float(ts["x_com"].iloc[-1] - ts["x_com"].iloc[0]),
                         "time_scale_A_over_A_phys": scale}
    g_par = v["g"] * np.sin(v["tilt"])          # gravity along the slope [m/s^2]
    # early acceleration: quadratic fit of x_com while every bond is intact
    b0 = r.info["bonds_initial"]
    intact = ts["bonds"].to_numpy() >= b0
    k_end = int(np.argmin(intact)) if not intact.all() else len(t)
    if k_end >= 4:
        c = np.polyfit(t[:k_end], ts["x_com"].to_numpy()[:k_end], 2)
        s["early_acceleration"] = {"a_x_m_s2": float(2 * c[0]), "g_sin_tilt": float(g_par),
                                   "t_fit_end_s": float(t[k_end - 1]), "records": k_end}
    s["first_fracture_s"] = None if intact.all() else float(t[k_end])
    cl = (slope_classify.classify_slide(t, ts["v_largest"].to_numpy(), g_par, n_largest=ts["n_largest"].to_numpy(),
                                        n=pk.n) if g_par > 0 else
          {"class": None, "t_switch": None, "why": "no downslope gravity (tilt = 0): no free slide to compare with"})
    s["classification"] = {**cl, "measure": "slide ratio v_L / (g sin(tilt) t) of the largest intact piece",
                           "threshold": slope_classify.SLIDE_RATIO,
                           "largest_piece_final": int(ts["n_largest"].iloc[-1]),
                           "v_largest_final_m_s": float(ts["v_largest"].iloc[-1])}
    cl = slope_classify.classify_run(t, ts["mobile"].to_numpy(), slope_classify.MOBILE_THRESHOLD)
    s["classification_mobile"] = {**cl, "measure": "mobile mass fraction (speed > surge_speed)",
                                  "threshold": slope_classify.MOBILE_THRESHOLD, "surge_speed_m_s": v["surge_speed"],
                                  "Ekin_at_threshold_J": 0.5 * slope_classify.MOBILE_THRESHOLD * M * v["surge_speed"] ** 2}
    s["Ekin"] = {"max_J": float(ek.max()), "final_J": float(ek[-1]), "mean_last_tenth_J": float(ek[late].mean())}
    s["anchor_fraction"] = v["anchor_fraction"]
    s["anchored_length_m"] = r.info["anchored_length_m"]
    s["viscous_final"] = int(ts["viscous"].iloc[-1])
    s["particles"] = int(pk.n)
    if "overburden" in sim.engines:
        # the force YADE holds at the end (the engine's configuration is in the manifest's info)
        s["overburden_total_in_yade_N"] = sim.engines["overburden"].applied_total()
    s["fragments"] = slope_classify.final_spectrum(r.out)


if __name__ == "__main__":
    scene.main("slope", TABLE, engines, build=build, summarize=summarize, check=check)
