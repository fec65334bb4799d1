"""Regenerate the lattice constants, by static linear solves (no YADE needed).

    /usr/bin/python3 -m yade_scripts.studies.calibrate                 (make calibrate)
    /usr/bin/python3 -m yade_scripts.studies.calibrate part=porosity   (make calibrate-porosity)

``part=modulus``: data/calibration.json's HCP modulus factor C (E = C kn / a) and the lattice Poisson ratios, on
HCP blocks of growing size.  ``part=porosity``: data/porosity_modulus.json, the Young's modulus of the lattice
with a fraction ``porosity`` of its bonds broken at start, as a fraction of the intact lattice's, and its Poisson
ratio, per dimension (mean and standard deviation over seeds; engines/model/material.py
measure_porosity_modulus)."""
import os
import sys
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: a threaded BLAS only waits on a busy machine
import time

import numpy as np

from engines.model import calibration, lattice, material, stiffness
from engines.run import params
from engines.run.params import ParamError

TABLE = {"part": params.Param("part", str, "modulus", "-", "what to regenerate: modulus (data/calibration.json, "
                              "HCP) or porosity (data/porosity_modulus.json)", "choice",
                              choices=("modulus", "porosity"))}
POROSITIES = [0.01, 0.02, 0.05, 0.1, 0.15, 0.2]
POROSITY_BLOCKS = {2: ((120.0, 1.0, 60.0), 5), 3: ((12.0, 12.0, 12.0), 3)}   # block [m] at a = 1 m, seeds

COMBOS = [(1.0 / 13.0, 2.0)]   # (shear_ratio, alpha_kr): the defaults (nu = 0.3 in 2D)
SIZES = [8, 12, 16]


def porosity(shear_ratio, alpha_kr):
    out = {"note": "E(porosity) / E(intact lattice) and nu_xz of the lattice with a fraction `porosity` of its bonds "
                   "broken at start (drawn as the scenes draw them), uniaxial tension along x by a static linear "
                   "solve, mean and standard deviation over seeds 1..n; shear_ratio 1/13, alpha_kr 2. "
                   "Regenerate: make calibrate-porosity."}
    for dim, (size, n) in POROSITY_BLOCKS.items():
        rows = []
        for p in POROSITIES:
            t0 = time.time()
            m = np.array([material.measure_porosity_modulus(size, 1.0, dim, p, s, shear_ratio, alpha_kr)
                          for s in range(1, n + 1)])
            rows.append({"porosity": p, "E_ratio": float(f"{m[:, 0].mean():.4g}"),
                         "E_ratio_sd": float(f"{m[:, 0].std(ddof=1):.2g}"), "nu_xz": float(f"{m[:, 1].mean():.4g}"),
                         "seconds": round(time.time() - t0, 1)})
            print(dim, rows[-1], file=sys.stderr)
        out[f"{dim}d"] = {"block_m": list(size), "a_m": 1.0, "seeds": n, "rows": rows}
    calibration.write_porosity(out)


def main(argv):
    try:
        kw, _ = params.parse(TABLE, argv)
    except ParamError as e:
        params.fail(e)
    if kw["part"] == "porosity":
        porosity(*COMBOS[0])
        return 0
    out = {"hcp": []}
    for r, akr in COMBOS:
        rows = []
        for L in SIZES:
            t0 = time.time()
            p = lattice.build_packing((L, L, L), 1.0, 3)
            kn, R = 1.0, 0.5
            ks = r * kn
            res = stiffness.static_tension(p, kn, ks, akr * ks * R * R, akr * ks * R * R, R)
            rows.append({"size_m": L, "particles": p.n, "C": res["E"] / kn, "nu_xz": res["nu_xz"],
                         "nu_xy": res["nu_xy"], "seconds": round(time.time() - t0, 2)})
            print(rows[-1], file=sys.stderr)
        best = rows[-1]
        out["hcp"].append({"shear_ratio": r, "alpha_kr": akr, "C": best["C"], "nu_xz": best["nu_xz"],
                           "nu_xy": best["nu_xy"], "by_size": rows})
    calibration.update("hcp", out["hcp"])   # keeps the creep section (make calibrate-creep)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
