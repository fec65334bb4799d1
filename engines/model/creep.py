"""The maths of the creep engine (paper Sect. 2) over numpy arrays; engines/yade/creep.py
gathers the arrays from YADE, calls these functions and writes the results back.

Bonds are given as an (m, 2) integer array ``ij`` of particle ids (0 <= id < n) with
per-bond arrays alongside it (same order).  Lengths are in m, forces in N, energies in J.

* melting: a bond's elastic energy U (``bond_energy``; with the normal stretch less its share of
  the local mean strain, ``deviatoric_stretch``, for ``melt_energy=deviatoric``), its melt rate
  lambda = 2 A_raw E^2 U / V (``creep_coefficient``, ``melt_rates``) and the probability
  1 - exp(-lambda Dt) that it melts in a pass of length Dt (``melt_probability``);
  refreezing of touching unbonded pairs at a fixed rate (``refreeze_probability``);
* fracture at a bond's strength with YADE's own criteria (``fracture_mask``);
* relax mode: the rest overlaps ``unp`` (rest length L0 = 2R - unp) of melted bonds after
  the deviatoric elastic strain is released (``relax_rest_overlaps``), the area-keeping
  correction in 2D (``bonded_triangles``, ``heron``, ``area_ratios``, ``keep_area``) and
  the neighbour exchange of melted bonds that would rest too long (``exchange_mask``);
* Delaunay flips in 2D: which bonds to flip and the new diagonals (``flip_plan``) and the
  triangles' reference areas shared out over the new triangles (``split_reference``).
"""
import math

import numpy as np

from . import portable

# With flips: the largest relative change of a rest length one melt may make for the area
# (keep_area) [-].  Fig. 4 spreading block (README): 2e-4, 1e-4 and 5e-5 measured; without a
# bound the flips rang the lattice (stopped as unstable at 4.0-4.8 yr), at 2e-4 it slumped after 5 yr.
AREA_STEP_MAX = 5e-5
# Largest lambda*Dt (melt probability per pass, lambda in 1/s, Dt in s) of any bond above which
# melting is under-counted enough for the engine to warn [-] (K study, README).
LAMBDA_DT_WARN = 0.2
# Smallest creep time 1/lambda_w (the melt-weighted rate) over the block's elastic response time L/c_p
# below which the engine warns that the creep rate is inertia-limited [-].  Measured: the Glen sweep's 2D
# block at 3e5 Pa has 9.5 and A -7.9 +- 2.8 % (30 and +2.9 % at 1.7e5 Pa), at ten times its A 2.8 and -47 %
# (tests/test_creep.py); the Weertman slab (make weertman) at 1.3-5.4 is 23-65 points off its slowest
# run's rate, while its deviatoric runs at 17.8 and 70 agree within 2.3 points.  Below it the error depends on the
# local damping D too (docs/notebook.md, damping below the warning): at ten times the sweep's A, A is 0.75, 0.53
# and 0.41 of the asked one at D = 0.15, 0.27 and 0.5, and at E = 1e8 Pa (the ratio 3.2 times higher) 0.81.
QUASI_STATIC_WARN = 10.0
CREEP_RATIO_CAP = 1e9   # the ratio reported when nothing melts (a finite timeseries value) [-]
RATIO_MIN = 0.25        # smallest rest-area ratio keep_area corrects by (degenerate triangles) [-]
BREAK_TOL = 1e-9        # relative margin of the fracture criteria (a force held at its strength breaks) [-]


def creep_coefficient(A_raw, E, V):
    """lambda / U = 2 A_raw E^2 / V [1/(J s)]: A_raw [Pa^-3 s^-1] the lattice's rate factor,
    E [Pa] Young's modulus, V [m^3] the volume one bond stands for."""
    return 2.0 * A_raw * E ** 2 / V


def bond_energy(fn2, fs2, mb2, mt2, kn, ks, kr, ktw):
    """Elastic energy [J] of bonds in their four springs, U = |F_n|^2/(2 k_n) + |F_s|^2/(2 k_s)
    + |M_b|^2/(2 k_r) + |M_t|^2/(2 k_tw), from the squared norms of their normal and shear
    forces and bending and twist moments; a spring of zero stiffness counts nothing."""
    ikn = 0.5 / kn
    iks = 0.5 / ks if ks > 0 else 0.0
    ikr = 0.5 / kr if kr > 0 else 0.0
    iktw = 0.5 / ktw if ktw > 0 else 0.0
    return (np.asarray(fn2, dtype=float) * ikn + np.asarray(fs2, dtype=float) * iks
            + np.asarray(mb2, dtype=float) * ikr + np.asarray(mt2, dtype=float) * iktw)


def deviatoric_stretch(ij, stretch, n):
    """Each bond's stretch less its share of the local mean strain [-]: s - (m_i + m_j) / 2, m_i the
    mean stretch of particle i's bonds (the volumetric strain a melt keeps, relax_rest_overlaps).
    A patch under a pressure alone has none; with ``melt_energy=deviatoric`` the melt rate comes
    from the normal force kn a (this) instead of kn a s."""
    ij = np.asarray(ij)
    stretch = np.asarray(stretch, dtype=float)
    if not len(ij):
        return stretch
    flat = ij.ravel()
    cnt = np.maximum(np.bincount(flat, minlength=n), 1)
    mean = np.bincount(flat, weights=np.repeat(stretch, 2), minlength=n) / cnt
    return stretch - 0.5 * (mean[ij[:, 0]] + mean[ij[:, 1]])


def melt_rates(energy, coef):
    """Melt rates lambda = coef U [1/s] of bonds of elastic energies U [J]."""
    return coef * np.asarray(energy, dtype=float)


def melt_probability(lam, dt):
    """Probability 1 - exp(-lambda dt) that a bond of melt rate lambda [1/s] melts in dt [s]."""
    return -portable.expm1(-np.asarray(lam, dtype=float) * dt)


def refreeze_probability(rate, dt):
    """Probability 1 - exp(-rate dt) that a touching unbonded pair refreezes in dt [s] (scalar)."""
    return -math.expm1(-rate * dt)


def fracture_mask(pen, unp, fs2, normal_adh, shear_adh, tan_phi, prev_unp, kn, tol):
    """Bonds at their strength, with YADE's criteria on the forces its law has computed:
    tension -F_n >= normalAdhesion, shear |F_s| >= max(shearAdhesion + F_n tan(phi), 0)
    (F_n = kn (pen - unp) [N], compression positive; ``fs2`` = |F_s|^2), both within a relative
    BREAK_TOL, or a rest overlap lowered by more than ``tol`` [m] since the last pass (a tensile
    yield: ``prev_unp``, NaN for a bond without a previous value).  Boolean array."""
    pen, unp = np.asarray(pen, dtype=float), np.asarray(unp, dtype=float)
    fn = kn * (pen - unp)
    ms = np.maximum(np.asarray(shear_adh, dtype=float) + fn * np.asarray(tan_phi, dtype=float), 0.0)
    with np.errstate(invalid="ignore"):
        yielded = np.asarray(prev_unp, dtype=float) - unp > tol
    return ((-fn >= np.asarray(normal_adh, dtype=float) * (1.0 - BREAK_TOL))
            | (np.asarray(fs2, dtype=float) >= ms * ms * (1.0 - BREAK_TOL)) | yielded)


def relax_rest_overlaps(ij, hit, unp, pen, a, n, dim, remove_trace=True):
    """New rest overlaps [m] of bonds after the bonds ``hit`` (indices) melted and refroze.

    A bond's stretch is (unp - pen) / a (extension positive).  A melted bond's rest overlap is
    moved by Delta a so that its stretch becomes the mean of the mean stretches of its two
    particles' bonds (their local volumetric strain); the others keep theirs.  With
    ``remove_trace`` the plastic strain's trace at each particle i, (dim / z_i) sum Delta over
    its z_i bonds, is then removed from every bond of the particle (half from each end), so the
    creep strain is deviatoric (incompressible ice); without it (``relax_volume=area``) keep_area
    keeps the volume instead."""
    ij = np.asarray(ij)
    delta = np.zeros(len(ij))
    delta[hit] = deviatoric_stretch(ij, (unp - pen) / a, n)[hit]
    if remove_trace:
        flat = ij.ravel()
        cnt = np.maximum(np.bincount(flat, minlength=n), 1)
        trace = dim * np.bincount(flat, weights=np.repeat(delta, 2), minlength=n) / cnt
        delta -= 0.5 * (trace[ij[:, 0]] + trace[ij[:, 1]]) / dim
    return unp - delta * a


def exchange_mask(hit, unp_new, pen, rest_ref, a, break_stretch):
    """Neighbour exchange: which of the melted bonds ``hit`` would rest longer than
    a (1 + break_stretch) (rest length rest_ref - unp_new [m]) while their spheres are apart
    (pen < 0); they break instead of refreezing.  Boolean array over hit."""
    hit = np.asarray(hit, dtype=np.int64)
    return (rest_ref - unp_new[hit] > (1.0 + break_stretch) * a) & (pen[hit] < 0)


def heron(la, lb, lc):
    """Area of triangles from their side lengths (0 where they violate the triangle inequality);
    scalars or arrays."""
    s = 0.5 * (la + lb + lc)
    return np.sqrt(np.maximum(s * (s - la) * (s - lb) * (s - lc), 0.0))


def lattice_triangle_area(a):
    """Area a^2 sqrt(3)/4 [m^2] of a triangle of the undeformed lattice of spacing a [m]."""
    return math.sqrt(3.0) / 4.0 * a ** 2


def bonded_triangles(ij, n):
    """The triangles of the bond graph: (T, 6) int64, the bond indices of edges ab, bc, ca, then
    the vertices a, b, c (c the largest id; each triangle once)."""
    idx = {}
    nb = [set() for _ in range(n)]
    for k, (i, j) in enumerate(np.asarray(ij).tolist()):
        idx[(i, j)] = idx[(j, i)] = k
        nb[i].add(j)
        nb[j].add(i)
    tri = []
    for k, (i, j) in enumerate(np.asarray(ij).tolist()):
        for m in nb[i] & nb[j]:
            if m > i and m > j:          # each triangle once, from its edge opposite the top vertex
                tri.append((k, idx[(j, m)], idx[(m, i)], i, j, m))
    return np.array(tri, dtype=np.int64).reshape(-1, 6)


def reference_areas(tri, tri_ref, a0):
    """Each triangle's reference area [m^2]: ``tri_ref[(p, q, r)]`` (vertex ids sorted) where the
    dict has it, else a0."""
    return np.array([tri_ref.get(tuple(sorted(t[3:])), a0) for t in np.asarray(tri).tolist()]
                    if len(tri) else [])


def area_ratios(tri, L, n, a0, ref=None):
    """Each particle's rest-area ratio: the summed rest areas (Heron, from the bonds' rest lengths
    L [m]) of its triangles over their summed reference areas, ``ref`` per triangle, or, with
    ``ref`` None, over a0 [m^2] each; 1 for a particle in no triangle, at least RATIO_MIN."""
    area = heron(L[tri[:, 0]], L[tri[:, 1]], L[tri[:, 2]])
    verts = tri[:, 3:]
    cnt = np.bincount(verts.ravel(), minlength=n)
    tot = np.bincount(verts.ravel(), weights=np.repeat(area, 3), minlength=n)
    if ref is not None:
        rsum = np.bincount(verts.ravel(), weights=np.repeat(ref, 3), minlength=n)
        ratio = np.where(cnt > 0, tot / np.where(cnt > 0, rsum, 1.0), 1.0)
    else:
        ratio = np.where(cnt > 0, tot / np.maximum(cnt, 1) / a0, 1.0)
    return np.maximum(ratio, RATIO_MIN)


def melt_weighted_rate(lam):
    """sum(lam^2) / sum(lam) [1/s]: the melt rate of the bonds the melting events come from.  A pass
    every Dt melts a bond at most once, so it under-counts the events by about this rate times Dt/2
    (for lam Dt << 1: 1 - exp(-x) = x - x^2/2), whatever a few extreme bonds do; 0 without melting."""
    lam = np.asarray(lam, dtype=float)
    tot = float(lam.sum())
    return float((lam * lam).sum()) / tot if tot > 0 else 0.0


def next_period(K, K_max, lam_w, dt_step, theta):
    """The pass period [steps] after a pass at period ``K`` whose melt-weighted rate
    (melt_weighted_rate) was ``lam_w`` [1/s], for ``melt_lambda_dt`` = theta > 0: the K at which
    lam_w K dt_step = theta, rounded down, at most 2K (a rate that grows after a quiet start is
    caught within a few passes) and within [1, K_max].  ``dt_step``: YADE's time step [s]."""
    want = K_max if lam_w <= 0 else math.floor(theta / (lam_w * dt_step))
    return int(max(1, min(K_max, 2 * K, want)))


def keep_area(ij, unp_new, hit, tri, rest_ref, n, a0, ref=None, step_max=None):
    """Rest overlaps [m] with the area kept (``relax_volume=area``, 2D): each melted bond
    (i, j) in ``hit`` has its rest length L0 = rest_ref - unp scaled by (r_i r_j)^(-1/4), r the
    particles' rest-area ratios (area_ratios, over the triangles ``tri``); that factor restores
    the area if every bond of a uniformly scaled patch is scaled by it.  With ``step_max`` the
    factor is clipped to 1 +- step_max (flips on: AREA_STEP_MAX)."""
    if not len(tri):
        return unp_new
    ij = np.asarray(ij)
    L = rest_ref - unp_new
    ratio = area_ratios(tri, L, n, a0, ref)
    f = np.ones(len(L))
    f[hit] = (ratio[ij[hit, 0]] * ratio[ij[hit, 1]]) ** -0.25
    if step_max is not None:
        f[hit] = np.clip(f[hit], 1.0 - step_max, 1.0 + step_max)
    return rest_ref - L * f


def keep_area_isotropic(ij, unp_new, hit, tri, rest_ref, n, a0, ref=None):
    """Rest overlaps [m] with the area kept isotropically (``relax_volume=isotropic``, 2D): the
    finite-strain form of the linear trace removal.  Every particle at an end of a melted bond in
    ``hit`` has its rest-area ratio r (area_ratios over the triangles ``tri``, after the melted
    bonds took their new rest lengths) restored by scaling the rest length L0 = rest_ref - unp of
    every bond (i, j) with such an end by (r_i r_j)^(-1/4): a uniform scaling of a patch by
    r^(-1/2) restores its area and adds no deviatoric strain (the linear rule removes the trace
    from all of a particle's bonds for the same reason).  No bound on the step."""
    if not len(tri) or not len(hit):
        return unp_new
    ij = np.asarray(ij)
    L = rest_ref - unp_new
    ratio = area_ratios(tri, L, n, a0, ref)
    touched = np.zeros(n, bool)
    touched[ij[hit].ravel()] = True
    r = np.where(touched, ratio, 1.0)
    f = (r[ij[:, 0]] * r[ij[:, 1]]) ** -0.25
    return rest_ref - L * f


def flip_plan(ij, tri, pos, L, touching, flip_angle):
    """Delaunay flips of a 2D bond graph.  A bond AB shared by two triangles ABC and ABD whose
    angles at C and D sum to more than pi + flip_angle [rad] (D inside ABC's circumcircle by a
    margin) is replaced by CD, unless CD is bonded, AB's spheres touch (``touching``) or ACBD is
    not convex.  Candidates go by decreasing angle sum; a triangle takes part in one flip per
    call.  ``pos`` (n, 2) positions [m], ``L`` the bonds' rest lengths [m].

    Returns a list of flips (k, A, B, C, D, (L_AB, L_AC, L_AD, L_BC, L_BD, |CD|)): k the index of
    AB in ``ij``, A and B its ends in its first triangle's order, then the lengths [m]
    split_reference takes."""
    if not len(tri):
        return []
    m = len(ij)
    va, vb, vc = tri[:, 3], tri[:, 4], tri[:, 5]
    edge = tri[:, :3].ravel()                                   # ab, bc, ca per triangle
    opp = np.column_stack([vc, va, vb]).ravel()                 # the vertex opposite each edge
    e1 = np.column_stack([va, vb, vc]).ravel()
    e2 = np.column_stack([vb, vc, va]).ravel()
    u, w = pos[e1] - pos[opp], pos[e2] - pos[opp]
    ang = portable.arctan2(np.abs(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]), (u * w).sum(1))
    cnt = np.bincount(edge, minlength=m)
    tot = np.bincount(edge, weights=ang, minlength=m)
    cand = np.nonzero((cnt == 2) & (tot > math.pi + flip_angle))[0]
    if not len(cand):
        return []
    order = np.argsort(edge, kind="stable")
    first = np.searchsorted(edge[order], cand)
    used = set()
    bonded = set(map(tuple, np.asarray(ij).tolist()))
    pair = {(min(p, q), max(p, q)): b for b, (p, q) in enumerate(np.asarray(ij).tolist())}
    plan = []
    for k in cand[np.argsort(-tot[cand], kind="stable")]:
        f0 = first[np.searchsorted(cand, k)]
        s0, s1 = order[f0], order[f0 + 1]
        t0, t1 = s0 // 3, s1 // 3
        if t0 in used or t1 in used:
            continue
        A, B = int(e1[s0]), int(e2[s0])
        C, D = int(opp[s0]), int(opp[s1])
        if (min(C, D), max(C, D)) in bonded or touching[k]:
            continue
        # convex quadrilateral: A and B on opposite sides of CD
        cd = pos[D] - pos[C]
        sa = cd[0] * (pos[A] - pos[C])[1] - cd[1] * (pos[A] - pos[C])[0]
        sb = cd[0] * (pos[B] - pos[C])[1] - cd[1] * (pos[B] - pos[C])[0]
        if sa * sb >= 0:
            continue
        lengths = (L[k], L[pair[(min(A, C), max(A, C))]], L[pair[(min(A, D), max(A, D))]],
                   L[pair[(min(B, C), max(B, C))]], L[pair[(min(B, D), max(B, D))]], float(np.hypot(*cd)))
        plan.append((int(k), A, B, C, D, lengths))
        used.update((t0, t1))
        bonded.add((min(C, D), max(C, D)))
    return plan


def split_reference(ref, ac, ad, bc, bd, cd):
    """A flip replaces triangles ABC and ABD by ACD and BCD (same quadrilateral): their summed
    reference area ``ref`` [m^2] is shared out in proportion to the new triangles' rest areas
    (Heron, from the rest lengths [m]), so A's and B's rest-area ratios are unchanged.
    Returns (reference of ACD, reference of BCD)."""
    s1, s2 = float(heron(ac, ad, cd)), float(heron(bc, bd, cd))
    w = s1 / (s1 + s2) if s1 + s2 > 0 else 0.5
    return ref * w, ref * (1.0 - w)


def wrap_angle(x):
    """Angles [rad] wrapped into [-pi, pi)."""
    return (np.asarray(x, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


def body_angles_2d(qy, qw):
    """Rotation angles [rad] about y of 2D particles (rotations about y only) from the y and w
    components of their orientation quaternions."""
    return 2.0 * portable.arctan2(np.asarray(qy, dtype=float), np.asarray(qw, dtype=float))


def bond_frame_2d(ij, pos):
    """Geometry of 2D bonds (x-z plane) from particle positions ``pos`` (n, 2) [m]: centre
    distance d [m], the bond direction's angle phi = atan2(dx, dz) [rad] (it grows with a
    positive rotation about y, as the particles' angles do) and the unit tangent t = (n_z, -n_x)
    along which a positive rotation about y moves a point at the normal n."""
    d = pos[ij[:, 1]] - pos[ij[:, 0]]
    dist = np.hypot(d[:, 0], d[:, 1])
    nrm = d / dist[:, None]
    return dist, portable.arctan2(d[:, 0], d[:, 1]), np.column_stack([nrm[:, 1], -nrm[:, 0]])


def shear_displacement_2d(us_ref, phi, phi_ref, th1, th1_ref, th2, th2_ref, r1, r2):
    """Tangential relative displacement [m] of the contact points of 2D bonds (signed along the
    bond tangent, see bond_frame_2d) since a reference state where it was ``us_ref``:
    r1 (dphi - dth1) + r2 (dphi - dth2), the total form of the shear increments that
    YADE's ScGeom accumulates (relative velocity of the contact points at the spheres' radii);
    a rigid rotation adds nothing.  The two differences are wrapped separately, so pieces that
    turn over keep their shear."""
    dphi = phi - phi_ref
    return us_ref + r1 * wrap_angle(dphi - (th1 - th1_ref)) + r2 * wrap_angle(dphi - (th2 - th2_ref))


def bending_angle_2d(th1, th2, beta_ref):
    """Relative rotation [rad] of the two particles of 2D bonds since their bending reference
    (YADE's total-form bending, ScGeom6D::getBending, about y): wrap(th1 - th2 - beta_ref)."""
    return wrap_angle(th1 - th2 - beta_ref)
