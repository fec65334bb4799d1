"""Regenerate data/calibration.json: the HCP modulus factor C (E = C kn / a) and the
lattice Poisson ratios, by static linear solves of HCP blocks of growing size
(no YADE needed).  Run:  /usr/bin/python3 -m yade_scripts.studies.calibrate   (make calibrate).
It takes no options (``TABLE`` is empty: any word is refused)."""
import sys
import time

from engines.model import calibration, lattice, stiffness
from engines.run import params
from engines.run.params import ParamError

TABLE = {}

COMBOS = [(1.0 / 13.0, 2.0)]   # (shear_ratio, alpha_kr): the defaults (nu = 0.3 in 2D)
SIZES = [8, 12, 16]


def main(argv):
    try:
        params.parse(TABLE, argv)
    except ParamError as e:
        params.fail(e)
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
