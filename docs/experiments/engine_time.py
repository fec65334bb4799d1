"""Where a whole run's wall time goes: the share of each engine over one complete run of a scene, and
how often each engine really ran (the collider runs only when a body has moved its Verlet distance).

    /usr/bin/python3 docs/experiments/engine_time.py SCENE [key=value ...]
    e.g. docs/experiments/engine_time.py slope anchor_fraction=0.2 seed=1      (a line of make slope-sweep)
         docs/experiments/engine_time.py glen_creep dim=3 Lx=6 Ly=6 Lz=6 stress=3e4 t_end=222.22 ...

``make bench`` times the first few thousand steps of a fresh block; a sweep run spends most of its
time in a later state (debris on the slope's frictionless bed, a creeping sample), so this runs the
scene exactly as its script builds it, through the project's runner with YADE's engine timers on, to
its t_end, and prints each engine's seconds and share, the runner's own share (records, stepping from
Python), each engine's runs (``execCount``) against the steps, and the interactions at the end.  The
stock engines' sum is what the same run costs under YADE's engines alone: the floor below which the
run cannot go without fewer steps.
"""
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
from engines.run.launch import load_scene  # noqa: E402
from engines.yade import env as yade_env  # noqa: E402
from yade_scripts.studies import bench  # noqa: E402


def main(argv):
    if not argv or "=" in argv[0]:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    name, words = argv[0], {}
    for w in argv[1:]:
        k, _, v = w.partition("=")
        words[k] = v
    yade_env.load(1)
    mod = load_scene(name)
    with tempfile.TemporaryDirectory() as tmp:
        sim, run, domain = bench.build(mod, name, [f"{k}={v}" for k, v in words.items()], os.path.join(tmp, "r"))
        O = sim.O
        dt = sim.setup.dt
        O.timingEnabled = True
        t0 = time.perf_counter()
        it0 = O.iter
        run.run(dt, engines_state=sim.engines_state, domain=domain)
        wall = time.perf_counter() - t0
        steps = O.iter - it0
        rows = []
        for e in O.engines:
            key = getattr(e, "label", "") if type(e).__name__ == "PyRunner" else type(e).__name__
            rows.append((key, e.execTime * 1e-9, e.execCount))
        n_inter = sum(1 for i in O.interactions if i.isReal)
    stock = sum(s for n, s, _ in rows if n in bench.STOCK)
    print(f"{name} {' '.join(f'{k}={v}' for k, v in words.items())}: {sim.setup.packing.n} particles, "
          f"{steps} steps, dt {dt:.3g} s, wall {wall:.1f} s ({1e3 * wall / steps:.3f} ms a step)")
    print("| engine | s | share | runs |")
    print("|---|---|---|---|")
    for n, s, c in rows:
        print(f"| {n} | {s:.1f} | {100 * s / wall:.1f} % | {c} |")
    rest = wall - sum(s for _, s, _ in rows)
    print(f"| runner (records, Python stepping, checks) | {rest:.1f} | {100 * rest / wall:.1f} % | - |")
    print(f"stock engines: {stock:.1f} s ({100 * stock / wall:.1f} %); wall / stock = {wall / stock:.2f}; "
          f"real interactions at the end: {n_inter}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
