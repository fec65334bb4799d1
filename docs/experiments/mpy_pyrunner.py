"""Do the project's Python engines (PyRunners over numpy arrays of O.bodies / O.interactions) run under yade.mpy?

    mpiexec --allow-run-as-root --oversubscribe -n 3 /usr/bin/python3 docs/experiments/mpy_pyrunner.py
    (-n 2, -n 1 too; ~20 s)

A 12 x 10 x 8 bonded block (1188 particles, the scene of docs/experiments/mpy_block.py, bonded after
the split) gets, before mpy's split, four PyRunners registered the way engines/run/scene.py does
(``__main__._ice_engines[name].step()``):

* ``probe`` (every step): what the rank sees -- particles present, owned (``b.subdomain == rank``),
  real interactions, and the length of engines/yade/block.py ``particle_positions(n)`` (the
  runner's ``positions()``, which the water and dashpot engines read);
* ``dashpot`` -- the project's own engines/yade/dashpot.py ``Dashpot`` (C' = 1e5 N s/m) with a
  stub ``sim`` (O, runner.positions and step_positions, setup.packing.n), placed between the interaction loop and
  the integrator as the scenes place it;
* ``water`` -- the project's engines/yade/water.py ``Water`` (level at mid-height), after the
  integrator;
* ``creep_like`` -- what the creep engine does to bonds (engines/yade/creep.py: a pass over
  O.interactions, a seeded random draw per bond in O.interactions' order, bonds broken from
  Python): every 20 steps break each intact bond with probability 0.01 (seeded, same seed on
  every rank), then count the subdomain-crossing bonds that one rank holds broken and another
  holds intact.

Each engine catches its exception and records it, so the run goes on and one run shows all of
them.  Rank 0 prints one line per rank.

Result (YADE 2023.02a, mpi4py 3.1.4, Open MPI 4.1.4; measured 2026-12-17, 41 steps):

* PyRunners do run under mpy: on every rank, master included, every step (probe, dashpot and
  water: 40 calls each on every rank at -n 1, 2 and 3; creep_like 2).  mpy's own exchange is
  itself PyRunners, inserted at the split around the integrator: after the split the engine list
  is ForceResetter, collider, iloop, dashpot, isendRecvForcesRunner, NewtonIntegrator,
  sendRecvStatesRunner, water, creep_like, probe, waitForcesRunner, collisionChecker.
* What they see is the rank's part of the scene only.  -n 3: the master (rank 0) holds 0
  particles and 0 interactions (mpy.ERASE_REMOTE_MASTER = True, the default); worker 1 holds
  723 particles (594 owned + 129 mirror copies of worker 2's), 3198 real interactions; worker 2
  713 (594 owned + 119 mirrors), 3198; ``O.bodies[n-1]`` is None on ranks 0 and 1.  -n 2: the
  master 0 particles, the one worker all 1188 (6076 real interactions).
* ``particle_positions(n)`` (``yade._utils.coordsAndDisplacements``: every body present with a
  shape, in id order, the Subdomain bodies included) gives 725 rows on worker 1, 715 on worker 2,
  2 on the master (-n 3; 1 on the master at -n 2): row k is no longer body k.  The project's
  engines index their arrays by body id, so at the first step after the split:
  - ``Dashpot.step`` (engines/yade/dashpot.py) fails on all three ranks at -n 3:
    ``ValueError: operands could not be broadcast together with shapes (725,3) (1188,3)`` at
    ``v = (x - self.x_prev) / O.dt`` (shapes (715,3) on worker 2, (2,3) on the master);
  - ``Water.step`` (engines/yade/water.py) fails on all three ranks at -n 3: the same broadcast
    error at ``changed = np.nonzero(np.abs(F - self.F).max(axis=1) > tol)[0]``; at -n 2 it fails
    on the master only (``IndexError: index 1 is out of bounds for axis 0 with size 1`` at
    ``O.forces.setPermF(int(i), tuple(F[i]))``) and runs on the worker, which holds everything.
* Bonds broken from Python diverge across ranks: at -n 3, 316 subdomain-crossing bonds are held
  (and computed) by both workers; after the 2 creep_like passes 11 of them were broken on one
  worker and intact on the other.  Each rank draws its random numbers in its own O.interactions
  order, and nothing in mpy propagates a Python change of ``i.phys`` (or an
  ``O.interactions.erase``, which engines/yade/creep.py also does) to the other copy.
* With -n 1 (mpy.mpirun falls back to O.run) all four run without error (1188 rows, 6070 real
  interactions, no crossing pairs).

What it would take: (1) engines that work on the rank's own bodies by id, not by row: build the
id list per rank after the split (``[b.id for b in O.bodies if b and b.subdomain == rank]``),
read states per id (or a bulk reader that returns ids, e.g. coordsAndDisplacements plus the
matching id list), and apply forces only to owned ids (read from mpy.py, not measured here: a force added to a
mirror copy is lost, since isendRecvForces sends workers' forces only to the master and only for
the master's bodies, and sendRecvStates overwrites the mirrors' states every step); (2) any
global quantity (energies, bond counts, the water's submerged volume, creep diagnostics) reduced
over ranks with ``mpy.comm.allreduce``; (3) bond changes made in Python decided once per pair,
by the rank that owns ``min(id1, id2)``, and applied on both copies (exchange the broken pair
lists between neighbouring ranks each pass with mpi4py), with the random draws keyed by the
pair, not by O.interactions' order; (4) re-doing (1) after every re-collision or body
reallocation (mpy.REALLOCATE_FREQUENCY), because ownership and mirrors change; (5) the run loop
(engines/run/runner.py: checkpoints, records, guard) driven by ``mpy.mpirun`` on every rank with
records gathered on rank 0.  Bonding itself must be done after the split (the project's
block.bond() before the split loses every bond across a subdomain boundary, see
docs/experiments/mpy_block.py).
"""
import json
import os
import sys
import traceback

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


class Stub:
    pass


def main():
    import numpy as np
    import __main__
    import mpy_block as MB
    from engines.model import lattice, material
    from engines.yade import block, env
    from engines.yade.dashpot import Dashpot
    from engines.yade.water import Water
    env.load(1)
    from yade import O
    from yade import mpy as mp
    from yade.wrapper import PyRunner, NewtonIntegrator
    rank, np_ = mp.rank, mp.numThreads
    v = MB.ice_vals()
    packing = lattice.build_packing((12.0, 10.0, 8.0), v["a"], 3)
    micro = material.micro_params(v["E"], v["rho"], v["a"], v["eps_c"], 3, v["shear_ratio"], v["alpha_kr"],
                                  v["shear_strength_ratio"])
    dt = 2e-4
    O.reset()
    O.dt = dt
    h = block.build(O, packing, micro, v, 0.0)
    h["collider"].verletDist = 0.25 * micro.radius
    h["ip2"].setCohesionNow = True
    n = packing.n
    z = packing.pos[:, 2]
    for i in np.where(z < z.min() + 0.25)[0]:
        O.bodies[int(i)].state.blockedDOFs = "xyzXYZ"

    # the stub of engines/run/scene.py's sim that Dashpot and Water read
    sim = Stub()
    sim.O = O
    sim.runner = Stub()
    sim.runner.positions = lambda: block.particle_positions(n)
    sim.runner.step_positions = sim.runner.positions     # the dashpot's once-a-step read
    sim.setup = Stub()
    sim.setup.packing, sim.setup.micro = packing, micro
    sim.h = h

    log = {"rank": rank, "ranks": np_, "n": n, "errors": {}, "calls": {}}

    def guarded(name, fn):
        def step():
            log["calls"][name] = log["calls"].get(name, 0) + 1
            try:
                fn()
            except Exception as e:     # record the first failure of each engine, keep running
                if name not in log["errors"]:
                    log["errors"][name] = {"iter": O.iter, "error": f"{type(e).__name__}: {e}",
                                           "where": traceback.format_exc().strip().splitlines()[-3].strip()}
        return step

    def probe():
        present = [b.id for b in O.bodies if b is not None and b.id < n]
        owned = sum(1 for i in present if O.bodies[i].subdomain == rank) if np_ > 1 else len(present)
        log["probe"] = {"iter": O.iter, "particles_present": len(present), "owned": owned,
                        "real_interactions": sum(1 for i in O.interactions if i.isReal),
                        "particle_positions_rows": int(len(block.particle_positions(n))),
                        "O.bodies[n-1] is None": O.bodies[n - 1] is None}

    dash = Dashpot(sim, 1e5)
    dash._pairs()
    dash.x_prev = sim.runner.positions()
    water = Water(sim, float(z.mean()), 1025.0, 1.0, False, 1)

    rng_seed = 5

    def creep_like():
        rng = np.random.default_rng(rng_seed + O.iter)
        for i in O.interactions:
            if i.isReal and i.id1 < n and i.id2 < n and not i.phys.cohesionBroken:
                if rng.random() < 0.01:
                    block.break_bond(i)

    def half_broken():
        """Subdomain-crossing pairs: (id1, id2, broken) as this rank holds them."""
        out = []
        for i in O.interactions:
            if i.isReal and i.id1 < n and i.id2 < n and np_ > 1:
                if O.bodies[i.id1].subdomain != O.bodies[i.id2].subdomain:
                    out.append((min(i.id1, i.id2), max(i.id1, i.id2), bool(i.phys.cohesionBroken)))
        return out

    engines = {"probe": Stub(), "dashpot": Stub(), "water": Stub(), "creep_like": Stub()}
    engines["probe"].step = guarded("probe", probe)
    engines["dashpot"].step = guarded("dashpot", dash.step)
    engines["water"].step = guarded("water", water.step)
    engines["creep_like"].step = guarded("creep_like", creep_like)
    __main__._ice_engines = engines
    newton_at = [k for k, e in enumerate(O.engines) if isinstance(e, NewtonIntegrator)][0]
    O.engines = (O.engines[:newton_at]
                 + [PyRunner(command="_ice_engines['dashpot'].step()", iterPeriod=1, label="dashpot")]
                 + O.engines[newton_at:newton_at + 1]
                 + [PyRunner(command="_ice_engines['water'].step()", iterPeriod=1, label="water"),
                    PyRunner(command="_ice_engines['creep_like'].step()", iterPeriod=20, label="creep_like"),
                    PyRunner(command="_ice_engines['probe'].step()", iterPeriod=1, label="probe")]
                 + O.engines[newton_at + 1:])

    mp.DOMAIN_DECOMPOSITION = True
    MB.bond_after_split(O, mp, n, dt)       # split (np > 1) + zero-length bonding step
    mp.mpirun(40)
    log["engines_after_split"] = [type(e).__name__ + (f"({e.label})" if e.label else "") for e in O.engines]
    mine = half_broken()
    allpairs = mp.comm.gather(mine, root=0) if np_ > 1 else [mine]
    logs = mp.comm.gather(log, root=0) if np_ > 1 else [log]
    if rank == 0:
        seen = {}
        for lst in allpairs:
            for a, b, br in lst:
                seen.setdefault((a, b), []).append(br)
        shared = [k for k, s in seen.items() if len(s) > 1]
        diverged = [k for k in shared if len(set(seen[k])) > 1]
        for lg in logs:
            print(json.dumps(lg), flush=True)
        print(json.dumps({"steps": O.iter, "crossing_pairs_held_by_two_ranks": len(shared),
                          "of_them_broken_on_one_rank_intact_on_the_other": len(diverged)}), flush=True)
    if np_ > 1:
        mp.comm.barrier()


if __name__ == "__main__":
    main()
