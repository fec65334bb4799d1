"""Tests of the continuum Fig. 4 reference (analysis/fem/, its command line
analysis/stokes_spreading.py and the study analysis/stokes_refinement.py).

Run with Debian's interpreter (DOLFIN lives there):

    OMP_NUM_THREADS=1 /usr/bin/python3 -m pytest -q tests/test_stokes_spreading.py

The parameter, command-line refusal and geometry tests need no DOLFIN; the
solver tests skip without it.  All fast tests use coarse meshes (2-8 squares
across the height).  The first run in a fresh account JIT-compiles the UFL
forms (about 20-30 s, cached in ~/.cache/dijitso or $DIJITSO_CACHE_DIR); later
runs take a few seconds.
"""
import importlib.util
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from analysis.fem import geometry as geo  # noqa: E402
from analysis.fem import params as fp  # noqa: E402
from analysis.fem import solver as fs  # noqa: E402  (imports DOLFIN only when a solve starts)
from engines.run.params import ParamError  # noqa: E402

needs_dolfin = pytest.mark.skipif(importlib.util.find_spec("dolfin") is None,
                                  reason="python3-dolfin is not installed")

SCRIPT = ROOT / "analysis" / "stokes_spreading.py"
STUDY = ROOT / "analysis" / "stokes_refinement.py"
PY = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable

# Hand values for the default ice (rho = 917 kg/m^3, g = 9.81 m/s^2, A = 2.4e-24
# Pa^-3 s^-1) and H = 30 m, worked out by hand, not by the code:
# rho g H = 269 873.1 Pa, rho g H / 4 = 67 468.275 Pa, and the free-spreading rate of a
# slab e = A (rho g H / 4)^n (derivation in test_exact_uniformly_spreading_slab):
# n = 1: 1.6192386e-19 1/s; n = 3: 67 468.275^3 = 3.0711344e14 Pa^3, e = 7.3707225e-10 1/s.
RHO_G = 917.0 * 9.81  # Pa/m
SLAB_RATE = {1.0: 1.6192386e-19, 3.0: 7.3707225e-10}


# ---------------------------------------------------------------------------
# parameter handling and CLI refusal
# ---------------------------------------------------------------------------
def _cli(tmp_path, *args, script=SCRIPT, out=True):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    env.pop("YADE_BATCH", None)
    words = ([f"out={tmp_path / 'o'}"] if out else []) + list(args)
    return subprocess.run([PY, str(script), *words], capture_output=True, text=True, env=env, timeout=120)


def _refused(r, tmp_path, key):
    assert r.returncode == 2, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and f"'{key}'" in lines[0], r.stderr
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("arg,key", [
    ("bogus=1", "bogus"),
    ("cells=abc", "cells"),
    ("cells=0", "cells"),
    ("cells=12.5", "cells"),
    ("A=-1", "A"),
    ("solver=gauss", "solver"),
    ("half=maybe", "half"),
    ("out_years=0,3,9", "out_years"),  # beyond t_end_years = 7
    ("out_years=0,3,3", "out_years"),
    ("n=0.5", "n"),
    ("eps_reg=-1e-14", "eps_reg"),
    ("tol=0.5", "tol"),
    ("rho=paper", "rho"),
])
def test_cli_refuses_bad_keys(tmp_path, arg, key):
    _refused(_cli(tmp_path, arg), tmp_path, key)


def test_cli_needs_out(tmp_path):
    _refused(_cli(tmp_path, "cells=2", out=False), tmp_path, "out")


@pytest.mark.parametrize("arg,key", [
    ("levels=6:0.5", "levels"),            # one level only
    ("levels=6-0.5,12-0.25", "levels"),
    ("levels=0:0.5,12:0.25", "levels"),    # cells = 0
    ("cells=4", "cells"),                  # set through levels
    ("target=1.5", "target"),
    ("half=maybe", "half"),
])
def test_refinement_cli_refuses_bad_keys(tmp_path, arg, key):
    _refused(_cli(tmp_path, arg, script=STUDY), tmp_path, key)


def test_parameter_table_complete():
    """Every parameter has a unit, a source and a default inside its own range; the
    defaults are the solver's keywords (out is the command line's)."""
    for p in fp.TABLE.values():
        assert p.unit and p.source and p.doc, p.name
        if p.name != "out":
            p.check(p.default)
    assert set(fp.DEFAULTS) == set(fp.TABLE) - {"out"}
    assert fp.validate_params() == {**fp.DEFAULTS, "out_years": (0.0, 3.0, 5.0, 7.0)}


def test_validate_and_schedule():
    p = fp.validate_params(rho=fp.RHO_PAPER, out_years=[7, 0, 3, 5], dt_years=0.4)
    assert p["rho"] == 1000.0 and p["out_years"] == (0.0, 3.0, 5.0, 7.0)
    times = fs.output_schedule(p)
    for t in (3.0, 5.0, 7.0):  # every output time is hit exactly
        assert min(abs(np.array(times) - t)) < 1e-12
    assert max(np.diff(times)) <= 0.4 + 1e-12
    with pytest.raises(ParamError) as e:
        fp.validate_params(t_end_years=2.0)  # default out_years go to 7
    assert e.value.name == "out_years"
    with pytest.raises(ParamError) as e:
        fp.validate_params(cells=8.0)  # an integer is needed
    assert e.value.name == "cells"
    with pytest.raises(ParamError) as e:
        fp.validate_params(Lx=30.0)  # a scene parameter, not the FEM's
    assert e.value.name == "Lx"
    with pytest.raises(ParamError) as e:
        fs.initial_velocity(dt_years=0.5)  # no time stepping at t = 0
    assert e.value.name == "dt_years"


# ---------------------------------------------------------------------------
# geometry (plain numpy, known shapes)
# ---------------------------------------------------------------------------
def _rect(x0, x1, z0, z1):
    return np.array([[x0, z0], [x1, z0], [x1, z1], [x0, z1]], float)


def test_polygon_area_and_description():
    T = np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]])
    assert geo.polygon_area(T) == 6.0 and geo.polygon_area(T[::-1]) == -6.0
    P = np.array([[0.0, 0.0], [15.0, 0.0], [10.0, 20.0], [0.0, 30.0], [-10.0, 20.0], [-15.0, 0.0]])
    d = geo.describe(P, 30.0)
    # area: trapezoid 30 x 20 with top 20 (500 m^2) plus triangle 20 x 10 (100 m^2)
    assert d == dict(height=30.0, base_width=30.0, max_width=30.0, area=600.0)
    assert list(geo.signed_areas(T, np.array([[0, 1, 2], [0, 2, 1]]))) == [6.0, -6.0]


def test_outline_distance_known_cases():
    S = _rect(0, 1, 0, 1)
    assert geo.outline_distance(S, S + [0.1, 0.0]) == pytest.approx(0.1, abs=1e-12)
    # [0,2]^2 against [0,1]^2: the corner (2, 2) is sqrt(2) from the small square
    assert geo.outline_distance(S, 2 * S) == pytest.approx(math.sqrt(2.0), abs=1e-3)
    # upper surfaces of two trapezoids on the same base, tops 1 and 1.25
    T1 = np.array([[-2.0, 0.0], [2.0, 0.0], [1.0, 1.0], [-1.0, 1.0]])
    T2 = np.array([[-2.0, 0.0], [2.0, 0.0], [1.0, 1.25], [-1.0, 1.25]])
    assert geo.profile_difference(T1, T2, 1.0) == pytest.approx(0.25, abs=1e-12)
    assert math.isnan(geo.profile_difference(S, T1, 1.0))  # vertical sides: no single-valued z(x)


def test_boundary_path_and_mirror():
    """Boundary walk from (0, 0) towards +x, closed (full block) and open (half block),
    whatever order the edges come in."""
    x = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [-1.0, 1.0], [-1.0, 0.0]])
    edges = [(2, 3), (0, 4), (1, 2), (3, 4), (1, 0)]
    path = geo.boundary_path(edges, x)
    assert list(path) == [0, 1, 2, 3, 4]
    assert geo.polygon_area(x[path]) == 2.0  # counter-clockwise
    h = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    half = geo.boundary_path([(2, 3), (1, 2), (0, 1)], h)  # no centre-line edge: open
    assert list(half) == [0, 1, 2, 3]
    full = geo.mirror_half_outline(h[half])
    assert full.tolist() == [[0, 0], [1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0]]
    assert geo.polygon_area(full) == 2 * geo.polygon_area(h)


# ---------------------------------------------------------------------------
# solver tests
# ---------------------------------------------------------------------------
def _mirror_distance(P):
    """Max distance from each outline vertex to the nearest mirrored vertex."""
    M = P * np.array([-1.0, 1.0])
    d2 = np.sum((P[:, None, :] - M[None, :, :]) ** 2, axis=2)
    return float(np.sqrt(d2.min(axis=1)).max())


@needs_dolfin
def test_area_conservation_short_run():
    """Incompressible flow: the moving domain's area stays 900 m^2 within 0.5 %."""
    res = fs.run_spreading(cells=4, dt_years=0.5, t_end_years=2.0, out_years=(0, 1, 2))
    a0 = 30.0 * 30.0
    assert abs(res.snapshots[0].area - a0) < 1e-9 * a0
    for s in res.snapshots:
        assert abs(s.area - a0) / a0 < 5e-3, (s.t_years, s.area)
    # it does spread: lower and wider with time, bed stays flat
    h = [s.height for s in res.snapshots]
    w = [s.base_width for s in res.snapshots]
    assert h[0] > h[1] > h[2] and w[0] < w[1] < w[2]
    assert np.all(res.snapshots[-1].outline[:, 1] >= 0.0)


@needs_dolfin
def test_symmetry_full_block():
    """The full block (translation pinned at one point) spreads symmetrically
    about x = 0 and agrees with the half block (u_x = 0 on the centre line)."""
    kw = dict(cells=4, dt_years=0.5, t_end_years=1.0, out_years=(0, 1))
    full = fs.run_spreading(half=False, **kw)
    half = fs.run_spreading(half=True, **kw)
    H = 30.0
    for s in full.snapshots:
        assert _mirror_distance(s.outline) < 1e-8 * H
        assert abs(s.outline[:, 0].max() + s.outline[:, 0].min()) < 1e-8 * H
    sf, sh = full.snapshots[-1], half.snapshots[-1]
    assert sf.outline.shape == sh.outline.shape
    assert np.max(np.abs(sf.outline - sh.outline)) < 1e-6 * H
    assert abs(full.velocity0["u_top_centre_m_per_s"][0]) < 1e-8 * full.velocity0["max_speed_m_per_s"]


@needs_dolfin
def test_picard_newton_initial_velocity_agree():
    """Two independent nonlinear solvers give the same t = 0 velocity (to 1e-5 of
    the largest speed; both are converged to tol = 1e-8)."""
    _, sp = fs.initial_velocity(cells=4, solver="picard")
    _, sn = fs.initial_velocity(cells=4, solver="newton")
    for key in ("max_speed_m_per_s",):
        assert abs(sp[key] - sn[key]) / sn[key] < 1e-5
    for key in ("u_top_centre_m_per_s", "u_base_corner_m_per_s"):
        a, b = np.array(sp[key]), np.array(sn[key])
        assert np.max(np.abs(a - b)) / sn["max_speed_m_per_s"] < 1e-5
    # physically: base corner moves outward, top centre sinks
    assert sn["u_base_corner_m_per_s"][0] > 0 and sn["u_top_centre_m_per_s"][1] < 0
    assert sn["max_speed_at_m"][1] == pytest.approx(0.0, abs=1e-9)


@needs_dolfin
def test_mesh_resolutions_agree():
    """Initial max speed on two meshes (4 and 8 squares across) within 1 %."""
    _, s4 = fs.initial_velocity(cells=4)
    _, s8 = fs.initial_velocity(cells=8)
    assert abs(s4["max_speed_m_per_s"] - s8["max_speed_m_per_s"]) / s8["max_speed_m_per_s"] < 1e-2


@needs_dolfin
@pytest.mark.parametrize("n", [1.0, 3.0])
@pytest.mark.parametrize("solver", ["picard", "newton"])
def test_exact_uniformly_spreading_slab(n, solver):
    """Exact solution: a uniformly spreading slab (Weertman 1957, no water).

    Derivation.  Try u = e x, w = -e z (incompressible, u_z = 0 on z = 0,
    u_x = 0 on x = 0).  Then eps_xx = -eps_zz = e, eps_xz = 0, the effective
    strain rate is eps_e = sqrt(1/2 tr eps^2) = e and Glen's law gives the
    deviatoric stress tau_xx = -tau_zz = tau = (e/A)^(1/n), constant.  The
    vertical momentum balance with a stress-free top, d sigma_zz/dz = rho g,
    gives sigma_zz = -rho g (H - z); horizontal balance holds because nothing
    depends on x.  Hence p = rho g (H - z) - tau and
    sigma_xx = 2 tau - rho g (H - z).  A finite slab whose ends carry the
    traction sigma_xx(z) is in equilibrium without basal drag only if the
    depth-integrated end force vanishes (stress-free ends in the mean):
    int_0^H sigma_xx dz = 2 tau H - rho g H^2 / 2 = 0, so tau = rho g H / 4 and

        e = A (rho g H / 4)^n,   sigma_xx = rho g (z - H/2).

    and the pressure p = rho g (H - z) - rho g H / 4 = rho g (3 H / 4 - z).

    The solver is run with exactly this traction on the sides (stress free on
    top, where it vanishes); the solution is linear in x, z (velocity) and in z
    (pressure), so P2-P1 represents it exactly and the discrete solution must
    match to solver/regularisation precision on any mesh - for both n = 1 and
    n = 3 and for both nonlinear solvers, started from a wrong guess.  Both
    fields are compared with the hand values at the top of this file (for
    n = 3 the top sinks at e H = 0.6978069 m/yr; the pressure is 202 404.825 Pa
    at the bed and -67 468.275 Pa at the top, the same for every n and A).
    """
    H, W = 30.0, 30.0
    p = fp.validate_params(width=W, height=H, n=n)
    S = p["A"] * (p["rho"] * p["g"] * H) ** n
    st = fs.GlenStokes(W / H, 3, n, fp.eps_reg_value(p) / S, half=True, slab_traction=True)
    st.initial_guess()
    st.w.vector()[:] = 0.3 * st.w.vector()  # a wrong start: 30 % of the answer
    st.have_solution = True
    its = st.solve(solver, tol=1e-10, max_iter=300)
    assert its > 1
    e = SLAB_RATE[n]
    x = st.mesh.coordinates() * H
    U = st.vertex_velocity() * H * S
    scale = e * W / 2
    assert np.max(np.abs(U[:, 0] - e * x[:, 0])) / scale < 1e-6
    assert np.max(np.abs(U[:, 1] + e * x[:, 1])) / scale < 1e-6
    if n == 3.0:
        assert -U[:, 1].min() * 365.25 * 86400 == pytest.approx(0.6978069, rel=1e-6)
    pres = st.w.split(deepcopy=True)[1].compute_vertex_values(st.mesh) * RHO_G * H
    exact = 202404.825 - RHO_G * x[:, 1]
    assert np.max(np.abs(pres - exact)) / 202404.825 < 1e-6
    assert pres[np.argmax(x[:, 1])] == pytest.approx(-67468.275, rel=1e-5)


@needs_dolfin
def test_wide_slab_free_edges_spreads_at_weertman_rate():
    """With the real (stress-free) sides, a slab 20 times wider than thick
    spreads at its centre at the exact slab rate e = A (rho g H / 4)^3 (see
    the previous test): the end effects decay exponentially over a few H
    (measured: 3 % off at W/H = 6.7, 0.2 % at 10, < 1e-6 at 20)."""
    H = 30.0
    st, s = fs.initial_velocity(width=20 * H, height=H, cells=4)
    e = SLAB_RATE[3.0]
    assert s["slab_rate_A_rhogH_over_4_pow_n_per_s"] == pytest.approx(e, rel=1e-7)
    x = st.mesh.coordinates() * H
    U = st.vertex_velocity() * s["velocity_scale_m_per_s"]
    top = np.where(np.abs(x[:, 1] - H) < 1e-9)[0]
    top = top[np.argsort(x[top, 0])]
    # surface strain rate near the centre, and the sinking rate w = -e H
    exx = (U[top[4], 0] - U[top[0], 0]) / (x[top[4], 0] - x[top[0], 0])
    assert exx == pytest.approx(e, rel=1e-3)
    assert -U[top[0], 1] == pytest.approx(e * H, rel=1e-3)


@needs_dolfin
def test_time_scales_with_A_rho_g_H_pow_n():
    """The non-dimensional problem depends on time only through
    t A (rho g H)^n: ice 1e5 times softer and rho = 1000 (the paper's particle
    model values) gives the same outlines at correspondingly shorter times -
    the basis of the paper's rescaling of its runs to real time."""
    base = fs.run_spreading(cells=2, dt_years=1.0, t_end_years=2.0, out_years=(0, 2))
    k = 1e5 * (1000.0 / 917.0) ** 3
    soft = fs.run_spreading(cells=2, A=2.4e-24 * 1e5, rho=fp.RHO_PAPER, dt_years=1.0 / k,
                            t_end_years=2.0 / k, out_years=(0, 2.0 / k))
    assert np.max(np.abs(base.snapshots[-1].outline - soft.snapshots[-1].outline)) < 1e-9 * 30
    assert soft.velocity0["max_speed_m_per_s"] == pytest.approx(
        k * base.velocity0["max_speed_m_per_s"], rel=1e-9)


@needs_dolfin
def test_inverted_cells_stop_the_run():
    """A far too long explicit step folds the mesh: a clear error, no output."""
    with pytest.raises(RuntimeError, match="inverted"):
        fs.run_spreading(cells=2, dt_years=50.0, t_end_years=50.0, out_years=(0, 50),
                         scheme="euler")


@needs_dolfin
def test_cli_writes_outputs(tmp_path):
    r = _cli(tmp_path, "cells=2", "dt_years=1", "t_end_years=2", "out_years=0,2",
             "rho=1000")
    assert r.returncode == 0, r.stderr
    out = tmp_path / "o"
    rows = np.genfromtxt(out / "outlines.csv", delimiter=",", names=True)
    assert rows.dtype.names == ("t_years", "x", "z", "point_index")
    assert set(np.unique(rows["t_years"])) == {0.0, 2.0}
    summ = json.loads((out / "summary.json").read_text())
    assert summ["status"] == "complete" and summ["params"]["rho"] == 1000.0
    for k in ("heights_m", "base_widths_m", "areas_m2", "rel_area_change", "wall_time_s",
              "velocity_t0"):
        assert k in summ
    assert len(summ["heights_m"]) == 2 and summ["heights_m"][1] < 30.0


@needs_dolfin
@pytest.mark.slow
def test_refinement_converges(tmp_path):
    """Outline differences between successive levels shrink (about 1 min)."""
    from analysis import stokes_refinement as sr
    rows = sr.run_study(((4, 1.0), (8, 0.5), (16, 0.25)), verbose=False)
    d1, d2 = rows[1]["hausdorff_frac"], rows[2]["hausdorff_frac"]
    assert d2 < d1 and d2 < 0.01
