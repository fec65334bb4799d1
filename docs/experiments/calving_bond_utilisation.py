"""How close a calving block that breaks no bond comes to breaking one: the largest bond utilisation over
time, max over the intact ice bonds of max(tension / normalAdhesion, (|shear force| - Fn tan phi) /
shearAdhesion), the two ratios at which YADE's fragile CohFrict law breaks a bond when both adhesions are
scaled together (engines/yade/block.py; the law's shear strength is shearAdhesion + Fn tan phi, Fn the
compressive normal force).

    /usr/bin/python3 docs/experiments/calving_bond_utilisation.py [every=200] [key=value ...]
    e.g. docs/experiments/calving_bond_utilisation.py eps_c=3e-4 bed_drop_x=6 bed_drop_depth=10 \
             local_damping=-1 prestress=none fracture_start=0 t_end=3

The scene is built exactly as yade_scripts/calving.py builds it and stepped with its own engines
(``O.run(every, True)``), with a Python scan of the interactions every ``every`` steps.  While no bond
breaks, the run is the elastic run, and both adhesions scale with eps_c (normal kn eps_c a, shear a fixed
ratio of it); so the first bond breaks at eps_c = u_max x eps_c(run), where u_max is the peak utilisation
(below that eps_c the run would have differed from the first crack on).
That predicts, from one unbroken run, the eps_c below which the block cracks: a check on the bracket the
calving-strength runs measure (cracks at 1e-4, none from 1.5e-4).  The scan samples every ``every``
steps, so the peak it reports is a lower bound of the true one.  Prints the peak, its time, which
criterion it is (tension or shear), and the utilisation's largest value per second of simulated time.
"""
import math
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
from engines.run.launch import load_scene  # noqa: E402
from engines.run.params import Param, ParamError, fail, parse  # noqa: E402
from engines.yade import env as yade_env  # noqa: E402
from yade_scripts.studies import bench  # noqa: E402


TABLE = {"every": Param("every", int, 200, "steps", "steps between two scans of the bonds", "choice", lo=1, hi=10 ** 7)}


def utilisation(O, n_ice, a):
    """(largest utilisation, 'tension' or 'shear' at (x, z) of its bond's midpoint [m], intact ice bonds, HiDEM's) over
    the intact bonds now.  HiDEM's (joeatodd/HiDEM: stretch plus bending, no shear term) is the largest
    (dL + 0.05 a |dtheta|) / (bond strength / kn), dL = the bond's stretch -Fn / kn (compression negative) and
    |dtheta| = |bending moment| / kr its bending angle (the law's total-form moment), ``a`` the particle diameter
    [m], as (value, where)."""
    best, kind, bonds, where = 0.0, "-", 0, None
    hidem, hwhere = 0.0, None
    for i in O.interactions:
        if not i.isReal or i.id1 >= n_ice or i.id2 >= n_ice:
            continue
        ph = i.phys
        if ph.cohesionBroken or ph.normalAdhesion <= 0:
            continue
        bonds += 1
        n = i.geom.normal
        f = ph.normalForce
        fn = f[0] * n[0] + f[1] * n[1] + f[2] * n[2]          # compression positive
        ut = -fn / ph.normalAdhesion
        s = ph.shearForce
        fs = math.sqrt(s[0] ** 2 + s[1] ** 2 + s[2] ** 2)
        # the law's shear strength is shearAdhesion + Fn tan(phi) (unless cohesion disables friction): in
        # tension it is lower.  The friction part does not scale with eps_c, so this is the utilisation at
        # which the bond breaks when both adhesions are scaled together: (|Fs| - Fn tan phi) / shearAdhesion.
        fric = 0.0 if ph.cohesionDisablesFriction else fn * ph.tangensOfFrictionAngle
        us = (fs - fric) / ph.shearAdhesion if ph.shearAdhesion > 0 else 0.0
        if ph.kn > 0 and ph.kr > 0:
            # the threshold eps_c a is the tensile strength over kn: normalAdhesion = kn eps_c a (block.py)
            uh = (-fn / ph.kn + 0.05 * a * ph.moment_bending.norm() / ph.kr) / (ph.normalAdhesion / ph.kn)
            if uh > hidem:
                hidem, hwhere = uh, i
        if ut > best:
            best, kind, where = ut, "tension", i
        if us > best:
            best, kind, where = us, "shear", i

    def at(i):
        p1, p2 = O.bodies[i.id1].state.pos, O.bodies[i.id2].state.pos
        return f" at x = {0.5 * (p1[0] + p2[0]):.1f} m, z = {0.5 * (p1[2] + p2[2]):.1f} m"
    if where is not None:
        kind += at(where)
    return best, kind, bonds, (hidem, at(hwhere) if hwhere is not None else "")


def main(argv):
    own = [w for w in argv if w.partition("=")[0] in TABLE or "=" not in w]
    words = [w for w in argv if w not in own]      # the scene's own words, checked by the scene's parser
    yade_env.load(1)
    mod = load_scene("calving")
    with tempfile.TemporaryDirectory() as tmp:
        try:
            every = parse(TABLE, own)[0]["every"]
            sim, run, _ = bench.build(mod, "calving", words, os.path.join(tmp, "r"))
        except ParamError as e:
            fail(e)
        O = sim.O
        n_ice = sim.setup.packing.n
        t_end = run.p["t_end"]
        eps_c = run.p["eps_c"]
        a = run.p["a"]
        u, kind, bonds0, h = utilisation(O, n_ice, a)   # a prestressed start is loaded at t = 0 already
        peak, per_second, bonds = (u, O.time, kind), {int(O.time): u}, bonds0
        hpeak = (h[0], O.time, h[1])
        while O.time < t_end:
            O.run(every, True)
            u, kind, bonds, h = utilisation(O, n_ice, a)
            sec = int(O.time)
            per_second[sec] = max(per_second.get(sec, 0.0), u)
            if u > peak[0]:
                peak = (u, O.time, kind)
            if h[0] > hpeak[0]:
                hpeak = (h[0], O.time, h[1])
    print(f"calving {' '.join(words)}: {n_ice} particles, eps_c {eps_c:g}, "
          f"scan every {every} steps to t = {O.time:.3g} s; intact ice bonds {bonds0} -> {bonds}")
    if bonds < bonds0:      # the run is no longer the elastic one: only "it cracks at this eps_c" holds
        print(f"{bonds0 - bonds} bonds broke: the block cracks at eps_c = {eps_c:g}; no threshold from this run")
    else:
        print(f"peak utilisation {peak[0]:.3f} ({peak[2]}) at t = {peak[1]:.3g} s: the block cracks below "
              f"eps_c = {peak[0] * eps_c:.3g} or more (the sampled peak is a lower bound of the true one)")
    if bonds == bonds0:
        print(f"HiDEM's rule (stretch + 0.05 a |dtheta| against eps_c a, no shear): peak {hpeak[0]:.3f}{hpeak[2]} at "
              f"t = {hpeak[1]:.3g} s: under it the block would crack below eps_c = {hpeak[0] * eps_c:.3g} or more")
    print("largest utilisation per second: " + ", ".join(f"{s}-{s + 1} s {v:.3f}" for s, v in sorted(per_second.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
