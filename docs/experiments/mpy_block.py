"""One large elastic-brittle 3D block on YADE's own MPI mode (``yade.mpy``): 1 rank against 2 (and 3).

    /usr/bin/python3 docs/experiments/mpy_block.py [Lx=60 Ly=52 Lz=23] [steps=200] [ranks=1,2,3] \
        [repeats=2] [v_pull=0.3] [bond=after_split|project] [master_fix=1|0] [out=report/mpy_block.md]

(the defaults give 60 x 60 x 28 = 100 800 particles).  This driver runs, for each repeat, every
rank count in ``ranks`` in turn (interleaved: 1,2,3,1,2,3,...) as

    mpiexec --allow-run-as-root --oversubscribe -n R /usr/bin/python3 docs/experiments/mpy_block.py _worker ...

records ``uptime`` before and after each run, and writes ``out`` (markdown) and ``out`` with
``.json`` (every run's numbers).  Needs Debian's ``python3-mpi4py`` and ``openmpi-bin`` (both
already pulled in by ``yade``/``python3-yade``).

The scene is the project's: the packing (engines/model/lattice.py, HCP, a = 1 m), the micro
parameters (engines/model/material.py: E = 1e9 Pa, rho = 1000 kg/m^3, eps_c = 3e-4,
ks/kn = 1/13, alpha_kr = 2, shear strength = normal strength) and the YADE builder and bonding
step (engines/yade/block.py ``build`` and ``bond``, CohFrictMat beams with
Law2_ScGeom6D_CohFrictPhys_CohesionMoment, fragile), floor="none", gravity on.  The lowest
particle layer is fixed (all six dofs blocked) and the highest layer is pulled up at ``v_pull``
[m/s] (blocked dofs with a set velocity): the tensile wave it sends down doubles on reflection
at the fixed layer and breaks bonds there.  dt = 0.3 x the stable limit of a 6 x 6 x 6 block of
the same lattice (engines/model/ice.py ``stable_timestep``; the limit is set by the local
bond stiffness, not by the block size), rounded down to 3 digits as the project does.

How mpy is used (its documented non-interactive idiom, examples/mpi/testMPI_3D_bisection.py of
YADE): every rank executes this script and builds the same scene; ``mpy.DOMAIN_DECOMPOSITION =
True`` lets rank 0 split the particles by orthogonal recursive bisection; ``mpy.mpirun(n)``
splits the scene on its first call (rank 0 broadcasts it, every worker erases what it does not
own or touch) and then runs ``O.run(n, True)`` on every rank with mpy's PyRunners that exchange
forces and states each step; ``mpy.mergeScene()`` at the end gathers bodies and interactions
back on rank 0.  In mpy rank 0 is the *master*: it keeps only non-spherical bodies (boxes,
walls, facets) and never integrates particles, so **2 ranks = master + 1 worker** (all particles
on one process; it can only be slower than 1 rank) and 3 ranks = master + 2 workers (the first
count with 2 processes that integrate particles; on a 2-core machine the master's polling
competes with them).

Three things this script does that the documented idiom does not, each measured to be needed on
YADE 2023.02a (the numbers: docs/experiments/mpy_pyrunner.py and report/mpy_block.md):

* ``bond=after_split`` (default): the bonding step (engines/yade/block.py ``bond``: one step of
  zero length with ``setCohesionNow``, then every bond put at rest) is run *after* the split, on
  every rank.  The project's ``block.bond()`` before the split (``bond=project``) loses every
  bond across a subdomain boundary: the split erases each worker's remote bodies and
  re-imports the mirror copies without their interactions, so the collider recreates those
  pairs as plain frictional contacts.  ``Lx=12 Ly=10 Lz=8 steps=100 repeats=1 bond=project``
  (1188 particles, 6103 bonds): at 3 ranks 5786 bonds right after the split (317 lost, all of
  them subdomain-crossing), after 100 steps 5034 bonds against 5216 on 1 rank (-3.5 %) and
  Ekin -7.7 %; 2 ranks (one worker, no crossing pairs) agree exactly.  With bond=after_split
  (``steps=200``) 1, 2 and 3 ranks give 5166 bonds each and Ekin within 7e-13.
* ``master_fix=1`` (default): the master holds no moving body, so its NewtonIntegrator leaves
  ``maxVelocitySq = 0``, which InsertionSortCollider.isActivated() reads as "collide now";
  mpy's checkAndCollide sums that over ranks and every rank runs mpy's parallelCollide (Python
  loops over all bodies) every step (2 ranks, 100 800 particles, master_fix=0 -- measured with
  this script before the option existed, so with the fix absent: 2.33 s/step against 0.33 s/step
  on 1 rank just before, loads 3.3-5.9; a 12 x 10 x 8 block at 2 ranks ran mpy's parallelCollide
  in 20 of 20 steps without the fix, in 0 of 20 with it).  The fix wraps ``mpy.checkAndCollide`` so that the master sets its
  ``maxVelocitySq`` to 0.5 (what mpy itself sets after a collision) before the check; the
  workers' own displacements still trigger collisions.  ``master_fix=0`` measures without it.
* the collider's ``verletDist`` is set to an absolute 0.25 R (YADE's default is relative, and the
  master, which holds no sphere, then sets it to 0).

Physics measured at every ``samples`` point (timed apart from the stepping): intact bonds
(cohesive, not broken; each counted once, on the rank that owns its first body) and kinetic
energy (translational + rotational, over owned particles), summed over ranks; at the end the
scene is merged on rank 0 and both are counted again there on the merged scene (the numbers
reported as "final").  Wall time per step excludes building, bonding, the split (first step)
and the sampling; "CPU s/step by rank" is each rank's process time over the same steps (MPI
waits poll, so a waiting rank's CPU counts too).
"""
import json
import math
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, ROOT)

DEFAULTS = {"Lx": 60.0, "Ly": 52.0, "Lz": 23.0, "steps": 200, "samples": 4, "v_pull": 0.3,
            "ranks": "1,2,3", "repeats": 2, "bond": "after_split", "master_fix": 1, "out": os.path.join(ROOT, "report", "mpy_block.md")}


def parse(argv):
    vals = dict(DEFAULTS)
    for a in argv:
        k, _, v = a.partition("=")
        if k not in vals:
            raise SystemExit(f"unknown parameter {k!r} (known: {', '.join(vals)})")
        vals[k] = type(DEFAULTS[k])(v)
    return vals


# --------------------------------------------------------------------------- worker (one MPI rank)

def ice_vals():
    """The project's ice parameters (engines/run/params.py defaults) with rho = 1000, no floor."""
    return {"E": 1e9, "rho": 1000.0, "a": 1.0, "eps_c": 3e-4, "shear_ratio": 1.0 / 13.0, "alpha_kr": 2.0,
            "shear_strength_ratio": 1.0, "friction": 0.5, "contact_damping": 1e5, "damp_gravity": False,
            "g": 9.81, "tilt": 0.0, "floor": "none", "floor_friction": 0.5, "floor_kn": 1e8, "floor_ks": 1e7}


def local_stats(O, n, rank, np_):
    """(intact bonds, kinetic energy) of what this rank owns."""
    nb = 0
    for i in O.interactions:
        if i.id1 < n and i.id2 < n and i.isReal and not i.phys.cohesionBroken:
            if np_ == 1 or O.bodies[i.id1].subdomain == rank:
                nb += 1
    ek = 0.0
    for b in O.bodies:
        if b is None or b.id >= n or (np_ > 1 and b.subdomain != rank):
            continue
        s = b.state
        v, w = s.vel, s.angVel
        ek += 0.5 * s.mass * v.dot(v) + 0.5 * s.inertia[0] * w.dot(w)
    return nb, ek


def bond_after_split(O, mp, n, dt):
    """block.bond()'s zero-length bonding step, made after mpy's split so that every rank bonds
    the pairs it holds, those across subdomain boundaries included (each such pair is held, and
    computed, by both ranks), then puts every bond at rest as block.bond() does."""
    from yade.wrapper import InteractionLoop
    O.dt = 0.0
    mp.mpirun(1)                      # split (np > 1) + one step of zero length: cohesion set
    iloop = [e for e in O.engines if isinstance(e, InteractionLoop)][0]
    iloop.physDispatcher.functors[0].setCohesionNow = False
    for i in O.interactions:
        if i.isReal and i.id1 < n and i.id2 < n:
            i.phys.unp = i.geom.penetrationDepth
            i.phys.normalForce = (0.0, 0.0, 0.0)
    O.dt = dt


def worker(vals, json_path):
    t_start = time.time()
    import numpy as np
    from engines.model import ice, lattice, material
    from engines.yade import block, env
    env.load(1)
    from yade import O
    from yade import mpy as mp
    rank, np_ = mp.rank, mp.numThreads
    v = ice_vals()
    packing = lattice.build_packing((vals["Lx"], vals["Ly"], vals["Lz"]), v["a"], 3)
    micro = material.micro_params(v["E"], v["rho"], v["a"], v["eps_c"], 3, v["shear_ratio"], v["alpha_kr"],
                                  v["shear_strength_ratio"])
    small = lattice.build_packing((6.0, 6.0, 6.0), v["a"], 3)
    lim = 0.3 * ice.stable_timestep(small, micro, v)       # engines/run/setup.py round_down (3 digits)
    e = math.floor(math.log10(lim)) - 2
    dt = float(f"{math.floor(lim / 10.0 ** e * (1 + 1e-12))}e{e}")
    damping = material.local_damping_from_contact_damping(v["contact_damping"], micro.kn, micro.mass)
    O.reset()
    O.dt = dt
    scene = block.build(O, packing, micro, v, damping)
    scene["collider"].verletDist = 0.25 * micro.radius
    if vals["bond"] == "project":
        # engines/yade/block.py bond(): a zero-length step before the split.  mpy's split then
        # erases every remote body and re-imports the mirror bodies without their interactions:
        # the bonds across subdomain boundaries come back as plain frictional contacts.
        nb0 = block.bond(O, scene, packing)
    else:
        # the same bonding step, run *after* mpy's split (see bond_after_split below)
        scene["ip2"].setCohesionNow = True
        nb0 = len(packing.bonds)
    n = packing.n
    z = packing.pos[:, 2]
    bottom = np.where(z < z.min() + 0.25 * v["a"])[0]
    top = np.where(z > z.max() - 0.25 * v["a"])[0]
    for i in bottom:
        O.bodies[int(i)].state.blockedDOFs = "xyzXYZ"
    for i in top:
        s = O.bodies[int(i)].state
        s.blockedDOFs = "xyzXYZ"
        s.vel = (0.0, 0.0, vals["v_pull"])
    t_built = time.time()

    mp.DOMAIN_DECOMPOSITION = True
    mp.VERBOSE_OUTPUT = False
    collides = {"n": 0}
    parallel_collide = mp.parallelCollide

    def counted_collide():            # count mpy's parallel collision detections
        collides["n"] += 1
        return parallel_collide()
    mp.parallelCollide = counted_collide
    if vals["master_fix"]:
        # The master holds no moving body, so its NewtonIntegrator leaves maxVelocitySq = 0, which
        # InsertionSortCollider.isActivated() reads as "collide now": checkAndCollide's allreduce
        # then makes every rank run mpy's parallelCollide (Python loops over all bodies) every
        # step.  Tell the master's collider nothing moved far (0.5 is what mpy itself sets after
        # a collision); the workers' own displacements still trigger collisions when needed.
        check_and_collide = mp.checkAndCollide

        def master_quiet():
            if mp.rank == 0:
                from yade.wrapper import NewtonIntegrator
                for e in O.engines:
                    if isinstance(e, NewtonIntegrator):
                        e.maxVelocitySq = 0.5
            return check_and_collide()
        mp.checkAndCollide = master_quiet
    steps, nsamp = vals["steps"], max(1, vals["samples"])

    def barrier():
        if np_ > 1:
            mp.comm.barrier()

    def total(x):
        return mp.comm.allreduce(x) if np_ > 1 else x

    barrier()
    t0 = time.time()
    if vals["bond"] == "project":
        mp.mpirun(1)                  # splits the scene (np > 1), one step
    else:
        bond_after_split(O, mp, n, dt)
    barrier()
    t_split = time.time() - t0
    owned = total(sum(1 for b in O.bodies if b is not None and b.id < n and (np_ == 1 or b.subdomain == rank)))
    series = []
    nb, ek = local_stats(O, n, rank, np_)
    series.append({"step": O.iter, "bonds": total(nb), "Ekin": total(ek)})
    chunk = [(steps - 1) // nsamp + (1 if k < (steps - 1) % nsamp else 0) for k in range(nsamp)]
    collides_split = collides["n"]
    t_run = cpu_run = 0.0
    for c in chunk:
        barrier()
        t0, c0 = time.time(), time.process_time()
        mp.mpirun(c)
        barrier()
        t_run += time.time() - t0
        cpu_run += time.process_time() - c0
        nb, ek = local_stats(O, n, rank, np_)
        series.append({"step": O.iter, "bonds": total(nb), "Ekin": total(ek)})
    cpu = mp.comm.gather(cpu_run / (steps - 1), root=0) if np_ > 1 else [cpu_run / (steps - 1)]
    t0 = time.time()
    if np_ > 1:
        mp.mergeScene()
    t_merge = time.time() - t0
    if rank == 0:
        nb_m, ek_m = local_stats(O, n, 0, 1)
        nbodies = sum(1 for b in O.bodies if b is not None and b.id < n)
        res = {"ranks": np_, "particles": n, "bonds_initial": nb0, "dt": dt, "steps": O.iter,
               "steps_timed": steps - 1, "wall_per_step": t_run / (steps - 1), "t_run": t_run,
               "t_split_first_step": t_split, "t_build": t_built - t_start, "t_merge": t_merge,
               "owned_particles_sum": owned, "merged_particles": nbodies,
               "bonds_final": nb_m, "Ekin_final": ek_m, "series": series,
               "bottom": len(bottom), "top": len(top), "v_pull": vals["v_pull"], "bond": vals["bond"],
               "master_fix": vals["master_fix"], "parallel_collides_split": collides_split,
               "parallel_collides_timed": collides["n"] - collides_split,
               "cpu_per_step_by_rank": cpu}
        with open(json_path, "w") as f:
            json.dump(res, f)
        print(json.dumps({k: res[k] for k in res if k != "series"}), flush=True)


# --------------------------------------------------------------------------- driver

def uptime():
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def load1(s):
    try:
        return float(s.split("load average:")[1].split(",")[0])
    except Exception:
        return float("nan")


def run_one(vals, ranks, json_path):
    cmd = ["mpiexec", "--allow-run-as-root", "--oversubscribe", "-n", str(ranks), "/usr/bin/python3",
           os.path.abspath(__file__), "_worker", json_path] + [f"{k}={vals[k]}" for k in ("Lx", "Ly", "Lz", "steps",
                                                                                          "samples", "v_pull", "bond", "master_fix")]
    env = dict(os.environ, OMP_NUM_THREADS="1", OMPI_MCA_mpi_yield_when_idle="1")
    before = uptime()
    t0 = time.time()
    p = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.time() - t0
    after = uptime()
    if p.returncode != 0 or not os.path.exists(json_path):
        sys.stderr.write(p.stdout[-4000:] + p.stderr[-4000:])
        raise SystemExit(f"{ranks}-rank run failed with exit {p.returncode}")
    with open(json_path) as f:
        res = json.load(f)
    res.update({"uptime_before": before, "uptime_after": after, "load1_before": load1(before),
                "load1_after": load1(after), "process_wall": wall, "command": " ".join(cmd)})
    return res


def rel(a, b):
    return (a - b) / b if b else float("nan")


def report(vals, runs, out):
    ranks = sorted({r["ranks"] for r in runs})
    base = [r for r in runs if r["ranks"] == 1]
    lines = ["# yade.mpy: one elastic-brittle 3D block at 1, 2 and 3 ranks", "",
             f"Generated by `/usr/bin/python3 docs/experiments/mpy_block.py` "
             f"({' '.join(f'{k}={vals[k]}' for k in ('Lx', 'Ly', 'Lz', 'steps', 'ranks', 'repeats'))}), "
             f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, YADE 2023.02a (Debian), "
             f"{os.cpu_count()} cores shared with other work.", "",
             f"{runs[0]['particles']} particles, {runs[0]['bonds_initial']} bonds, dt = {runs[0]['dt']:.3g} s, "
             f"{runs[0]['steps']} steps ({runs[0]['steps_timed']} timed), v_pull = {vals['v_pull']} m/s, bond={vals['bond']}, master_fix={vals['master_fix']}. "
             "In mpy rank 0 is the master (no particles): 2 ranks = master + 1 worker, 3 = master + 2.", "",
             "| run | ranks | load (1 min) before / after | wall per step [s] | speed-up vs 1 rank (same repeat) "
             "| split + 1st step [s] | parallel collides (timed steps) | final bonds | d bonds vs 1 rank | final Ekin [J] "
             "| d Ekin vs 1 rank | CPU s/step by rank |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for k, r in enumerate(runs):
        b1 = [b for b in base if b["repeat"] == r["repeat"]]
        b1 = b1[0] if b1 else base[0]
        lines.append(f"| {k + 1} | {r['ranks']} | {r['load1_before']:.2f} / {r['load1_after']:.2f} | "
                     f"{r['wall_per_step']:.4f} | {b1['wall_per_step'] / r['wall_per_step']:.3f} | "
                     f"{r['t_split_first_step']:.1f} | {r['parallel_collides_timed']} | {r['bonds_final']} | "
                     f"{r['bonds_final'] - b1['bonds_final']:+d} ({rel(r['bonds_final'], b1['bonds_final']):+.2e}) | "
                     f"{r['Ekin_final']:.6g} | {rel(r['Ekin_final'], b1['Ekin_final']):+.2e} | "
                     + (", ".join(f"{c:.3f}" for c in r["cpu_per_step_by_rank"]) if "cpu_per_step_by_rank" in r else "-")
                     + " |")
    lines += ["", "Median wall per step by rank count: " + ", ".join(
        f"{R} rank(s) {sorted(r['wall_per_step'] for r in runs if r['ranks'] == R)[len([r for r in runs if r['ranks'] == R]) // 2]:.4f} s"
        for R in ranks), "",
        "Time series (intact bonds summed over ranks, Ekin [J]) of the first repeat:", "",
        "| step | " + " | ".join(f"{R} rank(s) bonds | Ekin" for R in ranks) + " |",
        "|---|" + "---|---|" * len(ranks)]
    first = {R: next(r for r in runs if r["ranks"] == R) for R in ranks}
    for j in range(len(first[ranks[0]]["series"])):
        row = [str(first[ranks[0]]["series"][j]["step"])]
        for R in ranks:
            s = first[R]["series"][j]
            row += [str(s["bonds"]), f"{s['Ekin']:.6g}"]
        lines.append("| " + " | ".join(row) + " |")
    lines += ["", "uptime beside each run:", ""]
    for k, r in enumerate(runs):
        lines.append(f"- run {k + 1} ({r['ranks']} ranks): before `{r['uptime_before']}`, after `{r['uptime_after']}`")
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    with open(out, "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.splitext(out)[0] + ".json", "w") as f:
        json.dump({"params": vals, "runs": runs}, f, indent=1)


def main(argv):
    if argv and argv[0] == "_worker":
        worker(parse(argv[2:]), argv[1])
        return
    vals = parse(argv)
    ranks = [int(x) for x in vals["ranks"].split(",")]
    runs = []
    tmp = os.path.join("/tmp", f"mpy_block_{os.getpid()}")
    os.makedirs(tmp, exist_ok=True)
    for rep in range(vals["repeats"]):
        for R in ranks:
            res = run_one(vals, R, os.path.join(tmp, f"r{rep}_{R}.json"))
            res["repeat"] = rep
            runs.append(res)
            print(f"repeat {rep} ranks {R}: {res['wall_per_step']:.4f} s/step, bonds {res['bonds_final']}, "
                  f"Ekin {res['Ekin_final']:.6g} J, load {res['load1_before']:.2f}/{res['load1_after']:.2f}",
                  flush=True)
            report(vals, runs, vals["out"])    # rewritten after every run: a stopped sweep keeps its lines
    print(f"wrote {vals['out']}")


if __name__ == "__main__":
    main(sys.argv[1:])
