"""What HiDEM's porosity does to the ice's elastic constants: Young's modulus and Poisson's ratio of the 2D
lattice with a fraction of its bonds broken at start, by a linear static solve (no YADE, no dynamics).

    /usr/bin/python3 docs/experiments/porosity_modulus.py [Lx=60] [Lz=30] [a=1] [seeds=5] [porosity=0,0.01,0.05,0.1]

The block is the calving scene's (60 m x 30 m at a = 1 m by default), bonded as the scenes bond it, and the
bonds the porosity breaks drawn as the scenes draw them (engines/model/material.py measure_porosity_modulus:
uniaxial tension along x, the modulus and the Poisson ratio over the middle third).  Prints, per porosity, the
mean and standard deviation over the seeds of E / E(the same block intact) and of nu.  ``make calibrate-porosity``
stores the same measurement on a larger block (data/porosity_modulus.json).
"""
import os
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: a threaded BLAS only waits on a busy machine
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
from engines.model import material  # noqa: E402

SHEAR_RATIO, ALPHA_KR = 1.0 / 13.0, 2.0     # the scenes' defaults (engines/run/params.py)


def measure(Lx, Lz, a, porosity, seed):
    return material.measure_porosity_modulus((Lx, a, Lz), a, 2, porosity, seed, SHEAR_RATIO, ALPHA_KR)


def main(argv):
    kw = dict(w.split("=", 1) for w in argv)
    Lx, Lz, a = float(kw.get("Lx", 60)), float(kw.get("Lz", 30)), float(kw.get("a", 1))
    seeds = range(1, int(kw.get("seeds", 5)) + 1)
    ps = [float(p) for p in kw.get("porosity", "0,0.01,0.05,0.1").split(",")]
    print(f"block {Lx:g} m x {Lz:g} m, a = {a:g} m")
    print("| porosity | E / E(0) | nu | seeds |")
    print("|---|---|---|---|")
    for p in ps:
        m = np.array([measure(Lx, Lz, a, p, s) for s in seeds])
        e, nu = m[:, 0], m[:, 1]
        print(f"| {p:g} | {e.mean():.3f} ± {e.std(ddof=1) if len(e) > 1 else 0:.3f} | "
              f"{nu.mean():.3f} ± {nu.std(ddof=1) if len(nu) > 1 else 0:.3f} | {len(e)} |")


if __name__ == "__main__":
    main(sys.argv[1:])
