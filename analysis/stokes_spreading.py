#!/usr/bin/python3
"""Continuum reference for the Fig. 4 benchmark of Astrom et al. (2013): a
Glen-law ice block spreading on a frictionless bed, full Stokes in plane strain
(legacy DOLFIN; the solver, its physics and cost are described in
analysis/fem/solver.py)::

    /usr/bin/python3 analysis/stokes_spreading.py out=DIR key=value ...

The keys, their units, defaults, ranges and sources are the table
``analysis.fem.params.TABLE`` (width, height, rho, g, A, n, t_end_years,
out_years, cells, dt_years, solver, half, scheme, mesh_motion, eps_reg_rel,
eps_reg, tol, max_iter).  ``out`` is required.  An unknown or invalid key
stops the run with one line naming it and exit status 2, before DOLFIN is
imported or anything is written.

Writes DIR/outlines.csv (t_years, x, z, point_index; each outline counter-
clockwise from the bed centre, in m) and DIR/summary.json.  Exit status 1 if
the run fails (inverted mesh, nonlinear solve not converged).
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from analysis.fem import params as fp  # noqa: E402
from analysis.fem.results import write_outputs  # noqa: E402
from analysis.fem.solver import run_spreading  # noqa: E402
from engines.run.params import ParamError, fail, parse  # noqa: E402


def main(argv=None):
    try:
        vals, given = parse(fp.TABLE, argv)
        if "out" not in given:
            raise ParamError("out", "missing: give out=DIR")
        out = vals.pop("out")
        p = fp.validate_params(**vals)
    except ParamError as e:
        fail(e)
    try:
        res = run_spreading(**p, verbose=True)
    except RuntimeError as e:
        print(f"stokes_spreading: run failed: {e}", file=sys.stderr)
        return 1
    summ = write_outputs(res, out)
    v = summ["velocity_t0"]
    print(f"max |u|(t=0) = {v['max_speed_m_per_yr']:.4g} m/yr; "
          f"heights {['%.3f' % h for h in summ['heights_m']]} m; "
          f"base widths {['%.3f' % w for w in summ['base_widths_m']]} m; "
          f"wall {summ['wall_time_s']:.1f} s -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
