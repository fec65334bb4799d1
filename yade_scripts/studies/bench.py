"""Cost per particle-step of the project's loop against bare YADE (same scene, same
contact law, same thread count), both measured in this one run.

    /usr/bin/python3 -m yade_scripts.studies.bench [quick=1] [out=bench]      (make bench)

"bare" is ``O.run(N, True)`` on the built and bonded scene with only YADE's own
engines; "project" is the same scene driven by the project's runner (Python
stepping, stability checks every 100 steps, a timeseries record with a bond scan
every 100 steps -- what a 20,000-step run with the default 200 records does --
and the end snapshot).  Writes
``out``/bench.csv and prints a markdown table; the options are ``TABLE``.
"""
import os
import sys
import tempfile
import time

from engines.run import params as P, runner as R, scene
from engines.run.params import Param, ParamError
from engines.run.setup import Setup
from engines.yade import block, env as yade_env

TABLE = {p.name: p for p in (
    Param("quick", bool, False, "-", "a tenth of the steps (at least 50) per case", "choice"),
    Param("out", str, "bench", "-", "folder of bench.csv (relative to the checkout's root)", "choice"),
)}

CASES = [("2D 30 m x 30 m", dict(dim=2, Lx=30.0, Lz=30.0), 5000),
         ("2D 200 m x 50 m", dict(dim=2, Lx=200.0, Lz=50.0), 1000),
         ("3D 20 m x 20 m x 20 m", dict(dim=3, Lx=20.0, Ly=20.0, Lz=20.0), 600)]


def build(over):
    table = P.select(P.RUN + P.BLOCK + P.ICE + P.ENV)
    vals, _ = P.parse(table, [f"{k}={v}" for k, v in over.items()])
    setup = Setup(vals)
    from yade import O
    O.reset()
    O.dt = setup.dt
    h = block.build(O, setup.packing, setup.micro, vals, setup.damping)
    block.bond(O, h, setup.packing)
    return table, vals, setup, O, h


def main(argv):
    try:
        opts, _ = P.parse(TABLE, argv)
    except ParamError as e:
        P.fail(e)
    quick, out = opts["quick"], os.path.join(scene.root_dir(), opts["out"])
    yade_env.load(1)
    rows = []
    for name, over, n in CASES:
        if quick:
            n = max(50, n // 10)
        table, vals, setup, O, h = build(over)
        O.run(20, True)
        t0 = time.time()
        O.run(n, True)
        bare = time.time() - t0
        table, vals, setup, O, h = build(dict(over, t_end=n * setup.dt, record_every=100 * setup.dt))
        with tempfile.TemporaryDirectory() as d:
            vals["out"] = d
            run = R.Runner("bench", table, vals, set(), scene.root_dir())
            run.quiet = True
            run.prepare_output()
            run.bind(O, h["law"], h["newton"], h["mass"], h["radius"], h["ids"])
            run.info["energy_bound_J"] = 1e300
            lo, hi, ext = setup.domain()
            run.domain_extent = ext
            it0 = O.iter
            t0 = time.time()
            run.run(setup.dt, domain=(lo, hi))
            proj = time.time() - t0
            n_proj = O.iter - it0
        npart = setup.packing.n
        rows.append((name, npart, len(setup.packing.bonds), 1e6 * bare / (n * npart),
                     1e6 * proj / (n_proj * npart), (proj / n_proj) / (bare / n), 1e3 * bare / n))
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "bench.csv"), "w") as f:
        f.write("case,particles,bonds,bare_us_per_particle_step,project_us_per_particle_step,ratio,bare_ms_per_step\n")
        for r in rows:
            f.write(",".join(str(x) for x in r) + "\n")
    print("| case | particles | bonds | bare YADE (µs/particle-step) | project (µs/particle-step) | ratio | bare ms/step |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]:.3f} | {r[4]:.3f} | {r[5]:.3f} | {r[6]:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
