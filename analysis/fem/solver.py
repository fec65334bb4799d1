"""Glen-law full-Stokes solver and free-surface time loop (legacy DOLFIN 2019.2,
Debian ``python3-dolfin``), the continuum reference of the paper's Fig. 4.

The paper compared its particle model with Elmer/Ice: a 30 m x 30 m block of
ice on a bed with no friction, driven by gravity alone, spreading under its own
weight for about 7 years (snapshots at 0, 3, 5 and 7 yr).  This module solves
the same problem.  DOLFIN is imported on first use, not with the module.

Physics (SI units at the interface)
-----------------------------------
* Plane-strain, incompressible full Stokes, no inertia:
  ``div(2 eta eps(u)) - grad p + rho g = 0``, ``div u = 0``.
* Glen's law with exponent n:
  ``eta = 1/2 A^(-1/n) (eps_e^2 + eps_reg^2)^((1-n)/(2n))``,
  ``eps_e^2 = 1/2 tr(eps^2)`` (effective strain rate of the 2-D plane-strain
  tensor; the out-of-plane components vanish).  With this definition
  ``eps_ij = A tau_e^(n-1) tau_ij`` and ``tau_e^2 = 1/2 tr(tau^2)``.
* Regularisation: ``eps_reg = eps_reg_rel * A (rho g H / 4)^n``, i.e. a fixed
  fraction (default 1e-4) of the characteristic strain rate of the block.  It
  therefore scales with A (and with rho g H): for the defaults
  (A = 2.4e-24 Pa^-3 s^-1, rho = 917, H = 30 m) the characteristic rate is
  7.4e-10 1/s and eps_reg = 7.4e-14 1/s, far below every strain rate in the
  block, so the regularisation changes the viscosity by < 1e-6 except in
  near-rigid spots.  ``eps_reg`` (1/s) may be given explicitly instead.
* Boundary conditions: bed z = 0 free slip (u_z = 0, zero tangential
  traction - the bed is frictionless and bilateral: the ice can neither sink
  into it nor lift off); top and sides stress free.  A frictionless bed leaves
  a rigid horizontal translation undetermined.  It is removed by symmetry:
  ``half=True`` solves x >= 0 with u_x = 0 on the centre line x = 0;
  ``half=False`` solves the whole block and pins u_x = 0 at the single
  bottom-centre vertex (0, 0) - on the mirror-symmetric mesh used here the
  discrete solution is then mirror symmetric, which the tests check.
* Discretisation: Taylor-Hood P2-P1 on a structured 'crossed' triangle mesh
  (mirror symmetric about x = 0; every triangle has an interior vertex).
  ``cells`` is the number of mesh squares across the height.
* Nonlinear solve: Picard (fixed-point on the viscosity) or Newton (exact
  Jacobian from UFL, backtracking line search).  Both start from the linear
  Stokes solution with the viscosity of the slab strain rate, and each time
  step is warm-started from the previous velocity.
* Time stepping: the mesh is Lagrangian (every vertex moves with the ice
  velocity; the problem is isothermal with no advected fields, so only the
  boundary motion matters physically).  ``mesh_motion='harmonic'`` moves
  only the boundary vertices with the ice and places the interior ones by a
  harmonic extension (no measurable change for the 7-yr benchmark).
  ``scheme='heun'`` (default) is the explicit 2nd-order predictor-corrector,
  ``scheme='euler'`` forward Euler.  After every move the cells are checked
  for inversion; an inverted cell stops the run with a RuntimeError (no
  remeshing is implemented).
* Internally the equations are solved in non-dimensional form (length H,
  stress rho g H, strain rate A (rho g H)^n), which keeps the linear systems
  well scaled for any A.

Cost and JIT (measured on the 2-core dev machine, one thread): DOLFIN
JIT-compiles the forms and subdomains on first use (about 15-20 s in a fresh
account, ~1.6 MB in ~/.cache/dijitso, or $DIJITSO_CACHE_DIR); later runs reuse
the cache and start in about 1 s.  The default run (cells=12, dt 0.25 yr,
Newton) takes about 7 s; Picard needs ~30 iterations per solve against ~3-6
for Newton and is about 5 times slower.  Convergence: see
analysis/stokes_refinement.py.
"""
import math
import time

import numpy as np

from analysis.fem.geometry import boundary_path, describe, mirror_half_outline, signed_areas
from analysis.fem.params import ParamError, eps_reg_value, strain_rate_scale, validate_params
from analysis.fem.results import Snapshot, SpreadingResult
from engines.model.constants import SECONDS_PER_YEAR


def _dolfin():
    import dolfin

    dolfin.set_log_level(dolfin.LogLevel.WARNING)
    dolfin.parameters["form_compiler"]["optimize"] = True
    dolfin.parameters["form_compiler"]["cpp_optimize"] = True
    return dolfin


def _lu_method(dolfin):
    for m in ("mumps", "umfpack", "superlu", "default"):
        if dolfin.has_lu_solver_method(m):
            return m
    return "default"


class GlenStokes:
    """Non-dimensional Glen-law Stokes solver on a (moving) block mesh.

    Lengths are in units of H, stresses of rho g H, strain rates (and
    velocities / H) of S = A (rho g H)^n.  The mesh coordinates are
    non-dimensional.  ``slab_traction=True`` replaces the stress-free side
    and top conditions by the traction of the exact uniformly spreading slab
    (used by the analytic test): sigma_xx = z - 1/2, sigma_zz = z - 1,
    sigma_xz = 0 (non-dimensional), which is zero on the top z = 1.
    """

    BED, AXIS, FREE = 1, 2, 3

    def __init__(self, width_nd, cells, n, eps_reg_nd, half=True, slab_traction=False,
                 lu_method=None, quad_degree=4, mesh_motion="lagrangian"):
        d = self.d = _dolfin()
        self.half = bool(half)
        nz = int(cells)
        nxh = max(1, int(round(cells * width_nd / 2.0)))
        if self.half:
            mesh = d.RectangleMesh(d.Point(0.0, 0.0), d.Point(width_nd / 2.0, 1.0),
                                   nxh, nz, "crossed")
        else:
            mesh = d.RectangleMesh(d.Point(-width_nd / 2.0, 0.0),
                                   d.Point(width_nd / 2.0, 1.0), 2 * nxh, nz, "crossed")
        self.mesh = mesh
        self.width_nd = width_nd
        x = mesh.coordinates()
        # snap: the structured mesh is built in floating point; make the
        # centre line and bed exact so that symmetry and u_z = 0 stay exact.
        x[np.abs(x[:, 0]) < 1e-12, 0] = 0.0
        x[np.abs(x[:, 1]) < 1e-12, 1] = 0.0

        # facet markers, fixed to the topology (valid while the mesh moves)
        mf = d.MeshFunction("size_t", mesh, mesh.topology().dim() - 1, 0)
        d.CompiledSubDomain("on_boundary").mark(mf, self.FREE)
        d.CompiledSubDomain("on_boundary && near(x[1], 0.0)").mark(mf, self.BED)
        if self.half:
            d.CompiledSubDomain("on_boundary && near(x[0], 0.0)").mark(mf, self.AXIS)
        self.facets = mf

        P2 = d.VectorElement("P", mesh.ufl_cell(), 2)
        P1 = d.FiniteElement("P", mesh.ufl_cell(), 1)
        W = self.W = d.FunctionSpace(mesh, d.MixedElement([P2, P1]))
        self.bcs = [d.DirichletBC(W.sub(0).sub(1), d.Constant(0.0), mf, self.BED)]
        if self.half:
            self.bcs.append(d.DirichletBC(W.sub(0).sub(0), d.Constant(0.0), mf, self.AXIS))
        else:
            self.bcs.append(d.DirichletBC(W.sub(0).sub(0), d.Constant(0.0),
                                          "near(x[0], 0.0) && near(x[1], 0.0)",
                                          method="pointwise"))

        self.n = d.Constant(float(n))
        self.reg2 = d.Constant(float(eps_reg_nd) ** 2)
        self.c_slab = d.Constant(1.0 if slab_traction else 0.0)
        self.lu_method = lu_method or _lu_method(d)

        self.w = d.Function(W)  # current solution (u, p)
        self.wk = d.Function(W)  # Picard: previous iterate
        self.dw = d.Function(W)

        ds = d.Measure("ds", domain=mesh, subdomain_data=mf)
        # one fixed quadrature rule for every form: the residual, its Jacobian
        # and the Picard operator then describe the same discrete problem (with
        # UFL's automatic degree estimate the non-polynomial viscosity gets a
        # different rule in F and J, and Newton degrades to linear convergence).
        dx = d.dx(mesh, metadata={"quadrature_degree": int(quad_degree)})
        nrm = d.FacetNormal(mesh)
        X = d.SpatialCoordinate(mesh)
        f = d.Constant((0.0, -1.0))
        sig_slab = d.as_matrix([[X[1] - 0.5, 0.0], [0.0, X[1] - 1.0]])
        self._ds_free = ds(self.FREE)

        def eps(u):
            return d.sym(d.grad(u))

        def eta(u):
            e2 = 0.5 * d.inner(eps(u), eps(u)) + self.reg2
            return 0.5 * e2 ** ((1.0 - self.n) / (2.0 * self.n))

        self._eps, self._eta = eps, eta

        (u, p) = d.TrialFunctions(W)
        (v, q) = d.TestFunctions(W)
        uk, _ = d.split(self.wk)
        rhs = d.dot(f, v) * dx + self.c_slab * d.dot(d.dot(sig_slab, nrm), v) * ds(self.FREE)
        # Picard: viscosity from the previous iterate
        self.a_picard = (2.0 * eta(uk) * d.inner(eps(u), eps(v)) - p * d.div(v)
                         - q * d.div(u)) * dx
        self.L = rhs
        # linear Stokes with a given constant viscosity (initial guess)
        self.eta0 = d.Constant(1.0)
        self.a_lin = (2.0 * self.eta0 * d.inner(eps(u), eps(v)) - p * d.div(v)
                      - q * d.div(u)) * dx
        # Newton: full residual and its exact Jacobian
        uw, pw = d.split(self.w)
        self.F = (2.0 * eta(uw) * d.inner(eps(uw), eps(v)) - pw * d.div(v)
                  - q * d.div(uw)) * dx - rhs
        self.J = d.derivative(self.F, self.w, d.TrialFunction(W))
        self.bcs_h = [d.DirichletBC(bc) for bc in self.bcs]
        for bc in self.bcs_h:
            bc.homogenize()
        self.have_solution = False
        self.mesh_motion = mesh_motion
        if mesh_motion == "harmonic":
            V1 = self.V1 = d.FunctionSpace(mesh, "P", 1)
            ph, qh = d.TrialFunction(V1), d.TestFunction(V1)
            self.a_lap = d.inner(d.grad(ph), d.grad(qh)) * d.dx(mesh)
            self.L_lap = d.Constant(0.0) * qh * d.dx(mesh)
            self.g_lap = d.Function(V1)
            self.h_lap = d.Function(V1)
            bmf = d.MeshFunction("size_t", mesh, mesh.topology().dim() - 1, 0)
            d.CompiledSubDomain("on_boundary").mark(bmf, 1)
            self.bc_lap = d.DirichletBC(V1, self.g_lap, bmf, 1)
            self.v2d = d.vertex_to_dof_map(V1)
            self.x_ref = mesh.coordinates().copy()
            A_lap = d.assemble(self.a_lap)
            self.bc_lap.apply(A_lap)  # row replacement; A stays fixed
            self.b_lap = d.assemble(self.L_lap)
            self.lap_solver = d.LUSolver(A_lap, self.lu_method)
            bv = set()
            for fct in d.facets(mesh):
                if bmf[fct] == 1:
                    bv.update(int(v) for v in fct.entities(0))
            self.boundary_vertices = np.array(sorted(bv), dtype=int)
        elif mesh_motion != "lagrangian":
            raise ValueError(f"mesh_motion: unknown {mesh_motion!r}")

        # ordered outline (vertex indices), fixed to the topology
        self.outline_vertices = self._outline_loop()
        self.cells = mesh.cells().copy()
        self.sign0 = np.sign(self._signed_areas())

    # -- linear algebra ---------------------------------------------------
    def _solve_linear(self, a, L, bcs, out):
        d = self.d
        A, b = d.assemble_system(a, L, bcs)
        solver = d.LUSolver(A, self.lu_method)
        solver.solve(out.vector(), b)

    def _norm_u(self, w):
        u = w.split(deepcopy=True)[0]
        return float(np.linalg.norm(u.vector().get_local()))

    def initial_guess(self):
        """Linear Stokes with the viscosity of the slab strain rate (1/4)^n."""
        n = float(self.n)
        e0 = 0.25 ** n
        self.eta0.assign(0.5 * e0 ** ((1.0 - n) / n))
        self._solve_linear(self.a_lin, self.L, self.bcs, self.w)

    def solve(self, method="picard", tol=1e-8, max_iter=200):
        """Solve the nonlinear problem; returns the number of iterations."""
        if not self.have_solution:
            self.initial_guess()
        if method == "picard":
            its = self._picard(tol, max_iter)
        elif method == "newton":
            its = self._newton(tol, max_iter)
        else:
            raise ValueError(f"solver: unknown method {method!r}")
        self.have_solution = True
        return its

    def _picard(self, tol, max_iter):
        for it in range(1, max_iter + 1):
            self.wk.assign(self.w)
            self._solve_linear(self.a_picard, self.L, self.bcs, self.w)
            u_new = self.w.split(deepcopy=True)[0].vector().get_local()
            u_old = self.wk.split(deepcopy=True)[0].vector().get_local()
            change = np.linalg.norm(u_new - u_old) / max(np.linalg.norm(u_new), 1e-300)
            if change < tol:
                return it
        raise RuntimeError(f"Picard did not converge in {max_iter} iterations "
                           f"(last relative change {change:.3e})")

    def _residual_norm(self):
        d = self.d
        b = d.assemble(self.F)
        for bc in self.bcs_h:
            bc.apply(b)
        return b.norm("l2")

    def _newton(self, tol, max_iter):
        d = self.d
        r = self._residual_norm()
        change = float("nan")
        for it in range(1, max_iter + 1):
            A, b = d.assemble_system(self.J, -self.F, self.bcs_h)
            d.LUSolver(A, self.lu_method).solve(self.dw.vector(), b)
            w_old = self.w.vector().copy()
            r_old = r
            alpha = 1.0
            while True:
                self.w.vector()[:] = w_old + alpha * self.dw.vector()
                r = self._residual_norm()
                if r <= (1.0 - 1e-4 * alpha) * r_old or alpha < 1e-3:
                    break
                alpha *= 0.5
            u_new = self.w.split(deepcopy=True)[0].vector().get_local()
            du = self.dw.split(deepcopy=True)[0].vector().get_local()
            # the full Newton step estimates the error whatever the line search
            # did (near round-off the residual cannot decrease and alpha drops)
            change = np.linalg.norm(du) / max(np.linalg.norm(u_new), 1e-300)
            if change < tol:
                return it
        raise RuntimeError(f"Newton did not converge in {max_iter} iterations "
                           f"(last relative step {change:.3e}, residual {r:.3e})")

    # -- geometry -----------------------------------------------------------
    def vertex_velocity(self):
        """Velocity at the mesh vertices, shape (nverts, 2), non-dimensional."""
        u = self.w.split(deepcopy=True)[0]
        vals = u.compute_vertex_values(self.mesh)
        nv = self.mesh.num_vertices()
        return np.column_stack([vals[:nv], vals[nv:]])

    def _harmonic(self, disp):
        """Keep the boundary displacement; place the interior vertices by the
        harmonic extension of the total boundary displacement since t = 0,
        using the Laplacian of the initial mesh (so the mesh depends on the
        boundary only, not on the flow history).  No advected fields exist,
        so only the boundary motion is physical."""
        bv = self.boundary_vertices
        x = self.mesh.coordinates()
        total = x + disp - self.x_ref  # wanted total displacement (boundary part)
        out = disp.copy()
        for c in range(2):
            gv = np.zeros(self.mesh.num_vertices())
            gv[self.v2d[bv]] = total[bv, c]
            self.g_lap.vector().set_local(gv)
            self.g_lap.vector().apply("insert")
            b = self.b_lap.copy()
            self.bc_lap.apply(b)
            self.lap_solver.solve(self.h_lap.vector(), b)
            h = self.h_lap.vector().get_local()[self.v2d]
            out[:, c] = self.x_ref[:, c] + h - x[:, c]
        out[bv] = disp[bv]
        return out

    def move(self, disp):
        """Move every vertex by disp (nverts, 2) and check for inverted cells."""
        if self.mesh_motion == "harmonic":
            disp = self._harmonic(disp)
        x = self.mesh.coordinates()
        x += disp
        x[self.bed_vertices, 1] = 0.0  # u_z = 0 exactly there; keep it exact
        self.mesh.bounding_box_tree().build(self.mesh)
        sa = self._signed_areas()
        bad = np.sign(sa) != self.sign0
        if np.any(bad) or np.any(sa == 0):
            nbad = int(np.sum(bad | (sa == 0)))
            raise RuntimeError(
                f"inverted mesh: {nbad} cell(s) inverted or degenerate after the move; "
                "reduce dt_years or refine (no remeshing is implemented)")

    @property
    def bed_vertices(self):
        if not hasattr(self, "_bed_v"):
            ids = set()
            for fct in self.d.facets(self.mesh):
                if self.facets[fct] == self.BED:
                    ids.update(fct.entities(0))
            self._bed_v = np.array(sorted(ids), dtype=int)
        return self._bed_v

    def _signed_areas(self):
        return signed_areas(self.mesh.coordinates(), self.mesh.cells())

    def min_radius_ratio(self):
        rmin, _ = self.d.MeshQuality.radius_ratio_min_max(self.mesh)
        return float(rmin)

    def _outline_loop(self):
        """Ordered loop of exterior-boundary vertex indices (CCW).

        For the half mesh, the centre line is dropped and the path runs
        (0,0) -> bed -> side -> top -> (0, top).  For the full mesh the loop
        starts at (0,0) and runs counter-clockwise.
        """
        d = self.d
        mesh = self.mesh
        mesh.init(1, 2)
        edges = []
        for fct in d.facets(mesh):
            if fct.num_entities(2) != 1:
                continue
            if self.half and self.facets[fct] == self.AXIS:
                continue
            edges.append(tuple(int(v) for v in fct.entities(0)))
        return boundary_path(edges, mesh.coordinates())

    def outline(self):
        """Full-block outline (N,2), non-dimensional, CCW from (0,0)."""
        x = self.mesh.coordinates()
        P = x[self.outline_vertices].copy()
        if self.half:
            P = mirror_half_outline(P)
        return P


def output_schedule(p):
    """Time points (years) to step through: each output interval split evenly."""
    outs = list(p["out_years"])
    marks = sorted(set([0.0] + outs + [p["t_end_years"]]))
    times = [0.0]
    for a, b in zip(marks[:-1], marks[1:]):
        m = max(1, int(math.ceil((b - a) / p["dt_years"] - 1e-9)))
        times.extend(a + (b - a) * k / m for k in range(1, m + 1))
    return times


def velocity_summary(solver, p):
    """Initial velocity field summary in SI from a solved GlenStokes."""
    H = p["height"]
    vscale = H * p["A"] * (p["rho"] * p["g"] * H) ** p["n"]  # m/s
    x = solver.mesh.coordinates()
    U = solver.vertex_velocity() * vscale
    speed = np.sqrt(np.sum(U ** 2, axis=1))
    W2 = p["width"] / (2 * H)

    def at(xq, zq):
        i = int(np.argmin((x[:, 0] - xq) ** 2 + (x[:, 1] - zq) ** 2))
        return [float(U[i, 0]), float(U[i, 1])]

    imax = int(np.argmax(speed))
    top = at(0.0, 1.0)
    corner = at(W2, 0.0)
    return dict(
        max_speed_m_per_s=float(speed.max()),
        max_speed_m_per_yr=float(speed.max() * SECONDS_PER_YEAR),
        max_speed_at_m=[float(x[imax, 0] * H), float(x[imax, 1] * H)],
        u_top_centre_m_per_s=top,
        u_top_centre_m_per_yr=[v * SECONDS_PER_YEAR for v in top],
        u_base_corner_m_per_s=corner,
        u_base_corner_m_per_yr=[v * SECONDS_PER_YEAR for v in corner],
        base_spreading_rate_per_s=float(2 * corner[0] / p["width"]),
        slab_rate_A_rhogH_over_4_pow_n_per_s=strain_rate_scale(p),
    )


def run_spreading(verbose=False, **kw):
    """Spread a width x height Glen-law block on a frictionless bed.

    Keywords are those of :data:`analysis.fem.params.TABLE` but ``out``; the
    ones not given take its defaults.  Returns a :class:`SpreadingResult` with
    one :class:`Snapshot` per output time (outline polygon, height, base width,
    area) and the initial velocity summary ``velocity0`` (max |u|, u at the top
    centre and the base corner).
    Raises ParamError for invalid parameters and RuntimeError if the mesh
    inverts or a nonlinear solve fails.
    """
    p = validate_params(**kw)
    t_wall0 = time.perf_counter()
    d = _dolfin()
    H = p["height"]
    S = p["A"] * (p["rho"] * p["g"] * H) ** p["n"]  # strain-rate scale, 1/s
    st = GlenStokes(p["width"] / H, p["cells"], p["n"], eps_reg_value(p) / S,
                    half=p["half"], mesh_motion=p["mesh_motion"])
    res = SpreadingResult(params=p, dolfin_version=d.__version__)
    outs = set(round(t, 9) for t in p["out_years"])
    times = output_schedule(p)

    def snap(t):
        P = st.outline() * H
        desc = describe(P, H)
        res.snapshots.append(Snapshot(t_years=float(t), outline=P,
                                      min_radius_ratio=st.min_radius_ratio(), **desc))

    # t = 0 solve
    res.iterations.append(st.solve(p["solver"], p["tol"], p["max_iter"]))
    res.jit_and_setup_s = time.perf_counter() - t_wall0
    res.velocity0 = velocity_summary(st, p)
    if round(0.0, 9) in outs:
        snap(0.0)
    for k in range(1, len(times)):
        t0, t1 = times[k - 1], times[k]
        dt_nd = (t1 - t0) * SECONDS_PER_YEAR * S  # non-dimensional time step
        if k > 1:  # the velocity at t0 (k == 1: already solved)
            res.iterations.append(st.solve(p["solver"], p["tol"], p["max_iter"]))
        U0 = st.vertex_velocity()
        try:
            st.move(dt_nd * U0)
            if p["scheme"] == "heun":
                res.iterations.append(st.solve(p["solver"], p["tol"], p["max_iter"]))
                U1 = st.vertex_velocity()
                st.move(0.5 * dt_nd * (U1 - U0))
        except RuntimeError as e:
            raise RuntimeError(f"t = {t1:.4g} yr: {e}") from None
        res.n_steps += 1
        if round(t1, 9) in outs:
            snap(t1)
        if verbose:
            print(f"t = {t1:7.3f} yr  height = {st.outline()[:, 1].max() * H:.4f} m",
                  flush=True)
    res.wall_time_s = time.perf_counter() - t_wall0
    return res


def initial_velocity(slab_traction=False, **kw):
    """Solve only the t = 0 velocity field; returns (GlenStokes, summary dict).

    Keywords as for :func:`run_spreading`; the time stepping ones (t_end_years,
    out_years, dt_years, scheme, mesh_motion) do not apply.
    ``slab_traction=True`` applies the exact traction of a uniformly spreading
    slab on the sides (see GlenStokes) - for the analytic test only.
    """
    for k in ("t_end_years", "out_years", "dt_years", "scheme", "mesh_motion"):
        if k in kw:
            raise ParamError(k, "not used by the t = 0 solve")
    p = validate_params(t_end_years=0.0, out_years=(0.0,), **kw)
    H = p["height"]
    S = p["A"] * (p["rho"] * p["g"] * H) ** p["n"]
    st = GlenStokes(p["width"] / H, p["cells"], p["n"], eps_reg_value(p) / S,
                    half=p["half"], slab_traction=slab_traction)
    its = st.solve(p["solver"], p["tol"], p["max_iter"])
    summ = velocity_summary(st, p)
    summ["iterations"] = its
    summ["velocity_scale_m_per_s"] = H * S
    return st, summ
