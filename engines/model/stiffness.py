"""Linearised stiffness of a bonded packing (pure numpy/scipy, no YADE import).

The bond model is YADE's cohesive-frictional beam (``CohFrictPhys`` with moments):
for a bond i->j with unit normal n (i to j) and contact radii Ri, Rj the elastic
energy is

    U = 1/2 kn dn^2 + 1/2 ks |us|^2 + 1/2 kr |P dth|^2 + 1/2 ktw (n.dth)^2
    dn  = n.(uj - ui)                            (stretch)
    us  = P (uj - ui) + n x (Ri thi + Rj thj)    (shear at the contact point)
    dth = thj - thi                              (bending: P dth, twist: n.dth)

with P = I - n n.  (A rigid rotation gives us = 0 for touching spheres.)
Assembling U over all bonds gives the global stiffness matrix K.  It serves two
purposes that must not depend on YADE itself:

* the stable time step of the explicit (leapfrog) integrator: dt_crit = 2/omega_max
  with omega_max^2 the largest eigenvalue of M^-1 K (Lanczos, scipy eigsh);
* the calibration of the micro stiffness against the macroscopic Young's modulus
  by a static linear solve of a block in uniaxial tension (3D), checked against
  the closed form for the 2D triangular lattice.

Degrees of freedom per particle: 2D (x, z, rot_y); 3D (x, y, z, rot_x, rot_y, rot_z).
"""
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .strain import strains as bar_strains


def dofs_per_particle(dim):
    return 3 if dim == 2 else 6


def _cross_matrix(n):
    """(M,3,3) matrices C with C @ v = n x v."""
    C = np.zeros((len(n), 3, 3))
    C[:, 0, 1], C[:, 0, 2] = -n[:, 2], n[:, 1]
    C[:, 1, 0], C[:, 1, 2] = n[:, 2], -n[:, 0]
    C[:, 2, 0], C[:, 2, 1] = -n[:, 1], n[:, 0]
    return C


def assemble_stiffness(pos, bonds, kn, ks, kr, ktw, radius, dim, ground=None):
    """Global stiffness matrix (sparse CSR) of the bonded packing.

    pos    -- (N,3) positions [m]; bonds -- (M,2) index pairs
    kn, ks -- normal and shear stiffness [N/m] (scalars or (M,) arrays)
    kr,ktw -- bending and twist stiffness [N m/rad]
    radius -- contact radius per particle [m] (scalar or (N,))
    ground -- optional list of (indices, normal, kn, ks): springs to a fixed body
              (a floor) acting at the contact point R*n below the particle.
    """
    N = len(pos)
    M = len(bonds)
    R = np.broadcast_to(np.asarray(radius, float), (N,))
    kn, ks, kr, ktw = (np.broadcast_to(np.asarray(v, float), (M,)) for v in (kn, ks, kr, ktw))
    i, j = bonds[:, 0], bonds[:, 1]
    d = pos[j] - pos[i]
    n = d / np.linalg.norm(d, axis=1)[:, None]
    I3 = np.eye(3)[None]
    P = I3 - n[:, :, None] * n[:, None, :]
    C = _cross_matrix(n)
    # B maps the 12 dofs (ui, thi, uj, thj) to strains; rows: 1 normal, 3 shear, 3 bend, 1 twist
    Bn = np.zeros((M, 1, 12))
    Bn[:, 0, 0:3], Bn[:, 0, 6:9] = -n, n
    Bs = np.zeros((M, 3, 12))
    Bs[:, :, 0:3], Bs[:, :, 6:9] = -P, P
    Bs[:, :, 3:6] = C * R[i][:, None, None]
    Bs[:, :, 9:12] = C * R[j][:, None, None]
    Bb = np.zeros((M, 3, 12))
    Bb[:, :, 3:6], Bb[:, :, 9:12] = -P, P
    Bt = np.zeros((M, 1, 12))
    Bt[:, 0, 3:6], Bt[:, 0, 9:12] = -n, n
    Ke = (kn[:, None, None] * np.einsum("mki,mkj->mij", Bn, Bn)
          + ks[:, None, None] * np.einsum("mki,mkj->mij", Bs, Bs)
          + kr[:, None, None] * np.einsum("mki,mkj->mij", Bb, Bb)
          + ktw[:, None, None] * np.einsum("mki,mkj->mij", Bt, Bt))
    gl = np.concatenate([6 * i[:, None] + np.arange(6), 6 * j[:, None] + np.arange(6)], axis=1)
    rows = np.repeat(gl[:, :, None], 12, axis=2).ravel()
    cols = np.repeat(gl[:, None, :], 12, axis=1).ravel()
    vals = Ke.ravel()
    if ground:
        for idx, normal, gkn, gks in ground:
            idx = np.asarray(idx)
            g = np.asarray(normal, float) / np.linalg.norm(normal)
            Pg = np.eye(3) - np.outer(g, g)
            Cg = _cross_matrix(g[None])[0]
            for p in idx:
                # spring between particle p and a fixed point at distance R below it
                B = np.zeros((4, 6))
                B[0, 0:3] = g
                B[1:4, 0:3] = Pg
                B[1:4, 3:6] = -Cg * R[p]
                Kg = gkn * np.outer(B[0], B[0]) + gks * B[1:].T @ B[1:]
                gi = 6 * p + np.arange(6)
                rows = np.concatenate([rows, np.repeat(gi, 6)])
                cols = np.concatenate([cols, np.tile(gi, 6)])
                vals = np.concatenate([vals, Kg.ravel()])
    K = sp.coo_matrix((vals, (rows, cols)), shape=(6 * N, 6 * N)).tocsr()
    keep = active_dofs(N, dim)
    return K[keep][:, keep]


def active_dofs(N, dim):
    """Indices of the free dofs in the 6-per-particle layout (2D: x, z, rot_y)."""
    if dim == 3:
        return np.arange(6 * N)
    base = 6 * np.arange(N)[:, None]
    return (base + np.array([0, 2, 4])).ravel()


def mass_vector(mass, inertia, dim):
    """Diagonal of the mass matrix in the active-dof layout."""
    mass = np.asarray(mass, float)
    inertia = np.asarray(inertia, float)
    if dim == 2:
        return np.column_stack([mass, mass, inertia]).ravel()
    return np.column_stack([mass, mass, mass, inertia, inertia, inertia]).ravel()


def max_frequency(K, mvec):
    """Largest angular frequency omega_max [rad/s] of M^-1 K."""
    s = 1.0 / np.sqrt(mvec)
    A = sp.diags(s) @ K @ sp.diags(s)
    if A.shape[0] <= 600:
        lam = np.linalg.eigvalsh(A.toarray())[-1]
    else:
        lam = spla.eigsh(A, k=1, which="LA", return_eigenvectors=False, tol=1e-6,
                         v0=np.ones(A.shape[0]))[0]
    return float(np.sqrt(max(lam, 0.0)))


def critical_timestep(K, mvec):
    """Stability limit of the central-difference (leapfrog) scheme: 2/omega_max [s]."""
    return 2.0 / max_frequency(K, mvec)


# ---------------------------------------------------------------- calibration
def modulus_factor_2d(shear_ratio):
    """Closed form for the 2D triangular lattice (affine deformation is exact).

    With bond stiffnesses kn and ks = r kn and lattice spacing a, the monolayer of
    thickness a has Young's modulus  E = C(r) kn / a  with C = 2 sqrt(3) (1+r)/(3+r)
    and Poisson's ratio nu = (1-r)/(3+r)  (Lame constants per unit thickness:
    lambda = sqrt(3)/4 (kn-ks), mu = sqrt(3)/4 (kn+ks)).
    """
    r = shear_ratio
    return 2.0 * np.sqrt(3.0) * (1.0 + r) / (3.0 + r), (1.0 - r) / (3.0 + r)


def shear_ratio_for_poisson_2d(nu):
    """Inverse of nu = (1-r)/(3+r): the ks/kn ratio that gives Poisson's ratio nu."""
    return (1.0 - 3.0 * nu) / (1.0 + nu)


def static_tension(packing, kn, ks, kr, ktw, radius, strain=1e-5):
    """Uniaxial tension along x of a packing, by a linear static solve.

    The left face (first particle of every row) is held in x, one particle near
    its centre also in the transverse directions; the right face carries equal
    x-forces.  Strains are the least-squares slopes of the displacement field over
    the middle third of the block.  Returns dict(E, nu_xz, nu_xy, eps_x, stress)
    in SI units (E in Pa for the represented volume of the packing).
    """
    dim = packing.dim
    pos = packing.pos
    N = len(pos)
    K = assemble_stiffness(pos, packing.bonds, kn, ks, kr, ktw, radius, dim)
    nd = dofs_per_particle(dim)
    x = pos[:, 0]
    a = packing.a
    left = np.where(x < x.min() + 0.75 * a)[0]
    right = np.where(x > x.max() - 0.75 * a)[0]
    Lx, Ly, Lz = packing.size
    area = Ly * Lz
    # force giving roughly the requested strain for a modulus of order kn/a
    F = strain * kn / a * area
    f = np.zeros(nd * N)
    f[nd * right] = F / len(right)
    fixed = list(nd * left)
    centre = left[np.argmin(np.linalg.norm(pos[left, 1:] - pos[left, 1:].mean(0), axis=1))]
    if dim == 2:
        fixed += [nd * centre + 1]
    else:
        fixed += [nd * centre + 1, nd * centre + 2]
        other = left[np.argmax(np.abs(pos[left, 2] - pos[centre, 2]))]
        fixed += [nd * other + 1]
    free = np.setdiff1d(np.arange(nd * N), fixed)
    u = np.zeros(nd * N)
    u[free] = spla.spsolve(K[free][:, free].tocsc(), f[free])
    disp = np.column_stack([u[0::nd], u[1::nd], u[2::nd]]) if dim == 3 else \
        np.column_stack([u[0::nd], np.zeros(N), u[1::nd]])
    st = bar_strains(pos, pos + disp, dim)
    eps_x = st["eps_x"]
    stress = F / area
    out = {"E": stress / eps_x, "eps_x": eps_x, "stress": stress, "nu_xz": -st["eps_z"] / eps_x,
           "nu_xy": -st["eps_y"] / eps_x if dim == 3 else float("nan")}
    return out
