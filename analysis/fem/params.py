"""Parameters of the continuum Fig. 4 reference: one table of
:class:`engines.run.params.Param` (unit, default, valid range, source), the
checks between them, and the scales derived from them.

The table is kept apart from the scenes' ``REGISTRY`` (``rho``, ``g``, ``A``,
``out`` and ``out_years`` exist there with other meanings or ranges); the
command line parses it with :func:`engines.run.params.parse`.  Library calls
(:func:`analysis.fem.solver.run_spreading`) check their keywords with
:func:`validate_params`; both raise :class:`engines.run.params.ParamError`.
"""
import numpy as np

from engines.model import paper
from engines.run.params import Param, ParamError

RHO_PAPER = paper.RHO_ICE  # kg/m^3, the density stated in Astrom et al. (2013)
RHO_ICE = 917.0  # kg/m^3

TABLE = {p.name: p for p in (
    Param("out", str, "", "-", "output folder (command line only; required there)", "choice"),
    Param("width", float, 30.0, "m", "block width along x", "paper Fig. 4 (30 m x 30 m block)",
          lo=0, lo_open=True, hi=1e4),
    Param("height", float, 30.0, "m", "block height H along z", "paper Fig. 4", lo=0, lo_open=True, hi=1e4),
    Param("rho", float, RHO_ICE, "kg/m^3", "density of the ice", "Cuffey & Paterson 2010; paper: 1000",
          lo=1.0, hi=1e4),
    Param("g", float, 9.81, "m/s^2", "gravitational acceleration", "standard", lo=0, lo_open=True, hi=1000),
    Param("A", float, 2.4e-24, "Pa^-3 s^-1", "Glen's rate factor", "Cuffey & Paterson 2010, ice at 0 C",
          lo=0, lo_open=True, hi=1e-10),
    Param("n", float, 3.0, "-", "Glen exponent", "paper Sect. 3 (Glen's law, n = 3)", lo=1, hi=10),
    Param("t_end_years", float, 7.0, "yr", "physical time at the end of the run", "paper Fig. 4 (7 yr)",
          lo=0, hi=1e6),
    Param("out_years", list, [0.0, 3.0, 5.0, 7.0], "yr", "times of the outline snapshots (in [0, t_end_years])",
          "paper Fig. 4", lo=0, hi=1e6),
    Param("cells", int, 12, "-", "mesh squares across the height", "choice (convergence: "
          "analysis/stokes_refinement.py)", lo=1, hi=400),
    Param("dt_years", float, 0.25, "yr", "largest time step (each output interval is split evenly)",
          "choice (convergence: analysis/stokes_refinement.py)", lo=0, lo_open=True, hi=1e6),
    Param("solver", str, "newton", "-", "nonlinear solver: newton (exact Jacobian, line search) or picard",
          "choice (Newton: 3-6 iterations per solve, Picard about 30)", choices=("newton", "picard")),
    Param("half", bool, True, "-", "solve x >= 0 with u_x = 0 on x = 0 (false: the whole block, "
          "u_x = 0 at the bottom-centre vertex)", "choice (mirror symmetry)"),
    Param("scheme", str, "heun", "-", "time step: heun (2nd-order predictor-corrector) or euler",
          "choice", choices=("heun", "euler")),
    Param("mesh_motion", str, "lagrangian", "-", "lagrangian: every vertex moves with the ice; harmonic: "
          "boundary vertices do, interior ones follow a harmonic extension",
          "choice (no measurable change over 7 yr)", choices=("lagrangian", "harmonic")),
    Param("eps_reg_rel", float, 1e-4, "-", "viscosity regularisation eps_reg as a fraction of the slab rate "
          "A (rho g H / 4)^n", "choice (changes the viscosity by < 1e-6 outside near-rigid spots)",
          lo=0, lo_open=True, hi=1),
    Param("eps_reg", float, 0.0, "1/s", "viscosity regularisation strain rate; 0 = eps_reg_rel x the slab rate",
          "choice", lo=0, hi=1),
    Param("tol", float, 1e-8, "-", "convergence: relative velocity change (Picard) or Newton step",
          "choice", lo=0, lo_open=True, hi=1e-2, hi_open=True),
    Param("max_iter", int, 200, "-", "most nonlinear iterations per solve", "choice", lo=1, hi=100000),
)}

# keywords of the solver (every table entry but the command line's out folder)
SOLVER_KEYS = tuple(k for k in TABLE if k != "out")
DEFAULTS = {k: tuple(TABLE[k].default) if isinstance(TABLE[k].default, list) else TABLE[k].default
            for k in SOLVER_KEYS}
UNITS = {k: TABLE[k].unit for k in SOLVER_KEYS}


def validate_params(**kw):
    """Complete, checked solver parameters: the defaults updated by ``kw``.

    Values are converted as the command line's are (numbers to float, lists
    to floats); ``out_years`` comes back sorted, as a tuple.  Raises
    ParamError naming the first bad parameter."""
    p = dict(DEFAULTS)
    for k, v in kw.items():
        if k not in DEFAULTS:
            raise ParamError(k, "unknown for the FEM (known: " + ", ".join(SOLVER_KEYS) + ")")
        if isinstance(v, np.generic):
            v = v.item()
        if isinstance(v, tuple):
            v = list(v)
        if k == "eps_reg" and v is None:  # parameter records written before eps_reg=0 meant "derived"
            v = 0.0
        p[k] = TABLE[k].convert(v)
    outs = tuple(sorted(p["out_years"]))
    if len(outs) == 0:
        raise ParamError("out_years", "needs at least one output time")
    if len(set(outs)) != len(outs):
        raise ParamError("out_years", f"duplicate output times in {outs}")
    if outs[-1] > p["t_end_years"] * (1 + 1e-12):
        raise ParamError("out_years", f"output times {outs} must lie in [0, t_end_years={p['t_end_years']:g}]")
    p["out_years"] = outs
    return p


def strain_rate_scale(p):
    """A (rho g H / 4)^n: the free-spreading rate of a wide slab (1/s)."""
    return p["A"] * (p["rho"] * p["g"] * p["height"] / 4.0) ** p["n"]


def eps_reg_value(p):
    """The regularisation strain rate (1/s): eps_reg, or eps_reg_rel x the slab rate when eps_reg is 0."""
    if p.get("eps_reg"):
        return p["eps_reg"]
    return p["eps_reg_rel"] * strain_rate_scale(p)


def analytic_initial_area(p):
    """Area of the initial rectangle (m^2, per unit width m^3/m)."""
    return p["width"] * p["height"]
