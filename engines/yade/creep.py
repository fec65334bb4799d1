"""Viscous creep by random melting and refreezing of bonds (paper Sect. 2).

Every K steps (a YADE ``PyRunner``), over the time Dt since the last pass:

* every intact bond melts with probability 1 - exp(-lambda Dt), with
  lambda = 2 A_raw E^2 U / V: U the bond's elastic energy in all its springs
  (normal, shear, bending, twist; read from the bond's forces and moments),
  V the volume one bond stands for (block volume / initial bond count).
  ``melt_mode=relax`` (default): the bond melts and refreezes at once in its
  current configuration, except for its share of the local volumetric strain:
  its shear force and bending/twist references are reset and its rest length is
  set so that its stretch equals the mean stretch of the bonds of its two
  particles; the trace of the resulting plastic strain is then removed from the
  rest lengths of the particles' bonds.  The deviatoric elastic strain is
  released, the volumetric one is kept, so the flow is isochoric (ice is
  incompressible) and the bond never separates.  ``relax_volume=area`` (2D) keeps each
  particle's bonded-triangle rest area instead of the linear trace (finite strain, see
  keep_area); ``relax_flip`` > 0 (2D) re-triangulates the bonds by Delaunay flips as the lattice
  deforms (neighbour exchange at finite strain, see flip).  ``melt_mode=break``: the bond is broken as in a failure (the paper's
  literal rule); it can refreeze only while the pair still touches (refreezing
  is for touching pairs; YADE's createInteraction could bond separated spheres,
  with the cohesive fields set by hand, but no melt mode uses it).
* every touching pair without a bond refreezes with probability
  1 - exp(-lambda_f Dt): it becomes a bond again on the next step
  (``initCohesion``), keeping its current contact force and shear force, with the
  bending and twist references reset to the current orientation.

This gives strain rates eps_dot ~ lambda sigma / E ~ A sigma^3 (Glen's law) up to a
lattice constant c = A_measured / A_raw, measured by the glen_creep sweep and
stored in data/calibration.json; ``creep_mode=calibrated`` uses A_raw = A / c so
that a run gets the A it asks for, ``raw`` uses A_raw = A.  Fracture (a bond at
its strength) is detected by this engine's pass by default, see below.

Fracture of crept bonds (``creep_fracture``).  A relax-mode bond that has crept in
compression rests at an overlap ``unp`` that grows with the strain.  YADE 2023.02a erases a
fragile bond that fails in tension even while its spheres overlap; the collider then
recreates the pair as a fresh contact with no rest overlap, which repels with kn times the
whole overlap (measured on two spheres resting at an overlap of 0.2 R: a force 400 times the
bond strength, from the first step).  In a flowing block every such fracture injects
energy, and on the Figs. 5-6 slope the cascade broke 95 % of the bonds within 3 s.  With
``creep_fracture=pass`` (default) the engine switches YADE's fragility off for the ice
(material and bonds): a bond at its strength then yields (force held at the strength) and
this engine breaks it at its next pass; broken pairs stay in contact with their rest
overlap, take no tension, and are erased by YADE only once their spheres have separated
(``unpMax`` = 0), so a fracture never repels.  The criteria are YADE's own: tension
-F_n >= normalAdhesion (or ``unp`` lowered by a tensile yield since the last pass), shear
|F_s| >= shearAdhesion + F_n tan(phi).  The price is that fracture lags by up to K steps,
during which the bond carries its strength; a shear slip that unloads again before the pass
is not caught.  ``creep_fracture=law`` keeps YADE's fragile bonds (the kick included).

Random numbers come from their own seeded numpy generator whose state is saved
with checkpoints, so a restarted run draws the same numbers.
"""
import math
import sys
import time

import numpy as np

from ..model import calibration
from .block import ICE_LABEL, break_bond
AREA_STEP_MAX = 5e-5  # with flips: largest rest-length change one melt may make for the area (Fig. 4: 2e-4, 1e-4, 5e-5 measured, README)
LAMBDA_DT_WARN = 0.2   # melt probability per pass above which the engine warns (see the K study)


def heron(la, lb, lc):
    """Area of triangles from their side lengths (0 where they violate the triangle inequality);
    scalars or arrays."""
    s = 0.5 * (la + lb + lc)
    return np.sqrt(np.maximum(s * (s - la) * (s - lb) * (s - lc), 0.0))


class Creep:
    name = "creep"
    flip_angle = 0.0    # no flips unless __init__ (or a test's stub) sets one

    def __init__(self, sim, A, K, refreeze_rate, melt=True, mode="calibrated", seed=1, melt_mode="relax",
                 volume="linear", break_stretch=0.0, fracture="pass", flip=0.0):
        self.O = sim.O
        self.n = sim.setup.packing.n
        mp = sim.setup.micro
        self.kn, self.ks, self.kr, self.ktw = mp.kn, mp.ks, mp.kr, mp.ktw
        vol = sim.setup.packing.cell_volume * self.n
        nb = max(1, sim.runner.info["bonds_initial"])
        self.V = vol / nb
        self.A = A
        # calibrated: the constant exists (engines/run/checks.py refused the run otherwise)
        self.c = calibration.creep_constant(sim.setup.packing.dim) if mode == "calibrated" else 1.0
        self.A_raw = A / self.c
        self.E = sim.vals["E"]
        self.coef = 2.0 * self.A_raw * self.E ** 2 / self.V
        self.K = K
        self.refreeze_rate = refreeze_rate
        self.melt = melt
        self.melt_mode = melt_mode
        self.rest_ref = 2.0 * sim.setup.micro.radius
        self.volume = volume            # relax: how the volumetric part is kept (linear | area); see relax()
        self.break_stretch = break_stretch  # relax: a melted bond resting beyond a(1 + this) breaks (0: never)
        self.exchanged = 0
        self.flip_angle = flip          # relax: Delaunay flip hysteresis [rad] (0: no flips); see flip()
        self.flipped = 0
        self._tmpl = None               # (normalAdhesion, shearAdhesion, fragile, unpMax) of an intact bond, for flips
        self.fracture = fracture        # pass: this engine breaks bonds at their strength; law: YADE's fragile bonds
        self.fractured = 0              # bonds this engine broke at their strength
        self._unp = {}                  # (id1, id2) -> unp of every intact bond after the last pass
        self._tri_key, self._tri = None, None
        self._tri_ref = {}              # area mode with flips: (p, q, r) sorted -> reference area [m^2] (else a0)
        self.a = sim.setup.packing.a
        self.dim = sim.setup.packing.dim
        self.rng = np.random.default_rng([seed, 0x6372656570])
        self.t_last = sim.O.time
        self.melted = 0
        self.refrozen = 0
        self.passes = 0
        self.wall = 0.0
        self.max_lam_dt = 0.0      # largest lambda*Dt of any bond in any pass (accuracy needs << 1)
        self.loose = 0             # touching unbonded pairs at the last pass
        self.warned = False

    def step(self):
        t0 = time.perf_counter()
        O = self.O
        dt = O.time - self.t_last
        self.t_last = O.time
        if dt <= 0:
            return
        n = self.n
        bonds, energy, loose, unps, pens = [], [], [], [], []
        kn = self.kn
        ikn, iks = 0.5 / kn, 0.5 / self.ks if self.ks > 0 else 0.0
        ikr = 0.5 / self.kr if self.kr > 0 else 0.0
        iktw = 0.5 / self.ktw if self.ktw > 0 else 0.0
        check = self.fracture == "pass"
        old, new_unp, tol = self._unp, {}, 1e-12 * self.a
        for i in O.interactions:
            if not i.isReal or i.id1 >= n or i.id2 >= n:
                continue
            ph = i.phys
            if ph.cohesionBroken:
                loose.append(i)
                continue
            pen, unp = i.geom.penetrationDepth, ph.unp
            fs2 = ph.shearForce.squaredNorm()
            if check:
                # YADE's failure criteria on the forces the law has just computed (Fn > 0 compressive)
                fn = kn * (pen - unp)
                ms = max(ph.shearAdhesion + fn * ph.tangensOfFrictionAngle, 0.0)
                key = (i.id1, i.id2)
                prev = old.get(key)
                if (-fn >= ph.normalAdhesion * (1.0 - 1e-9) or fs2 >= ms * ms * (1.0 - 1e-9)
                        or (prev is not None and prev - unp > tol)):
                    break_bond(i)
                    self.fractured += 1
                    continue
                new_unp[key] = unp
            if self.melt:
                bonds.append(i)
                unps.append(unp)
                pens.append(pen)
                energy.append(ph.normalForce.squaredNorm() * ikn + fs2 * iks
                              + ph.moment_bending.squaredNorm() * ikr + ph.moment_twist.squaredNorm() * iktw)
        self._unp = new_unp
        if self.melt and bonds:
            lam = self.coef * np.asarray(energy)
            self.last_max_lam_dt = float(lam.max() * dt)
            self.max_lam_dt = max(self.max_lam_dt, self.last_max_lam_dt)
            if self.last_max_lam_dt > LAMBDA_DT_WARN and not self.warned:
                self.warned = True
                print(f"warning: creep pass too coarse at t={O.time:.4g} s: lambda*K*dt = "
                      f"{self.last_max_lam_dt:.2f} > {LAMBDA_DT_WARN} (melting under-counted); lower melt_period",
                      file=sys.stderr)
            p = -np.expm1(-lam * dt)
            hit = np.nonzero(self.rng.random(len(bonds)) < p)[0]
            if self.melt_mode == "break":
                for k in hit:
                    break_bond(bonds[k])
            elif len(hit):
                self.relax(bonds, hit, np.asarray(unps), np.asarray(pens))
            self.melted += len(hit)
        if self.flip_angle > 0 and bonds:
            self.flip(bonds)
        if self.refreeze_rate > 0 and loose:
            pf = -math.expm1(-self.refreeze_rate * dt)
            hit = np.nonzero(self.rng.random(len(loose)) < pf)[0]
            for k in hit:
                loose[k].phys.initCohesion = True
            self.refrozen += len(hit)
        self.loose = len(loose)
        self.passes += 1
        self.wall += time.perf_counter() - t0

    def relax(self, bonds, hit, unp, pen):
        """Release the deviatoric elastic strain of the bonds ``bonds[hit]``.

        A melted bond's rest length is changed by Delta (a fraction of a) so that
        its stretch becomes the mean stretch of its particles' bonds (their local
        volumetric strain).  Rest-length changes carry a plastic strain whose trace
        at particle i is (dim/z_i) sum Delta; that trace is then removed from every
        bond of the particles concerned, so the creep strain is deviatoric
        (incompressible ice)."""
        n, dim = self.n, self.dim
        ij = np.array([(b.id1, b.id2) for b in bonds])
        # bond stretch (extension positive) relative to its rest state, per unit length
        stretch = (unp - pen) / self.a
        flat = ij.ravel()
        cnt = np.maximum(np.bincount(flat, minlength=n), 1)
        mean = np.bincount(flat, weights=np.repeat(stretch, 2), minlength=n) / cnt
        delta = np.zeros(len(bonds))
        delta[hit] = stretch[hit] - 0.5 * (mean[ij[hit, 0]] + mean[ij[hit, 1]])
        if self.volume == "linear":
            trace = dim * np.bincount(flat, weights=np.repeat(delta, 2), minlength=n) / cnt
            delta -= 0.5 * (trace[ij[:, 0]] + trace[ij[:, 1]]) / dim
        new = unp - delta * self.a
        if self.volume == "area":
            new = self.keep_area(ij, new, hit)
        hitset = set(int(k) for k in hit)
        if self.break_stretch > 0:
            # neighbour exchange: a melted bond that would rest longer than a(1 + s) breaks instead (its
            # spheres are apart: no force, no repulsion); touching pairs refreeze at refreeze_rate
            gone = [k for k in hitset if self.rest_ref - new[k] > (1.0 + self.break_stretch) * self.a and pen[k] < 0]
            for k in gone:
                break_bond(bonds[k])
                hitset.discard(k)
                new[k] = unp[k]
            self.exchanged += len(gone)
        touched = np.nonzero(np.abs(new - unp) > 0)[0]
        check = self.fracture == "pass"
        for k in touched:
            b = bonds[k]
            b.phys.unp = new[k]
            if check:       # every bond passed to relax is intact and has its entry from step()
                self._unp[(b.id1, b.id2)] = float(new[k])
        for k in hitset:
            b = bonds[k]
            b.phys.shearForce = (0.0, 0.0, 0.0)
            b.phys.initCohesion = True

    def flip(self, bonds):
        """Delaunay edge flips (2D, relax mode): the lattice's neighbour exchange at finite strain.

        A bond AB shared by two bonded triangles ABC and ABD whose angles at C and D sum to more
        than pi + ``flip_angle`` (D inside the circumcircle of ABC, by a margin: no ping-pong) is
        replaced by the other diagonal CD of the convex quadrilateral, bonded where it is (rest
        length = current distance: no force) with an intact bond's strengths.  The
        quadrilateral's area and its particles are unchanged, so the flip keeps the volume; it
        only changes which neighbours carry the stress, as a melted bond between particles that
        have drifted apart and a refrozen one between particles that have come together would.
        YADE bonds separated spheres through ``createInteraction`` with the cohesive fields set
        by hand (``initCohesion`` alone leaves a separated pair without adhesion).  AB's spheres
        are apart (a touching AB is not flipped) and the pair is erased: a broken pair would keep
        its rest length, push as a contact between separated spheres and refreeze across CD.
        The triangles' reference areas are shared out (_split_ref), and with flips on one melt
        moves a rest length by at most AREA_STEP_MAX for the area (keep_area): without these two
        the Fig. 4 block was stopped as unstable at 3.9 yr and at 4.0-4.8 yr (README)."""
        from yade import utils
        O, n = self.O, self.n
        live = [b for b in bonds if not b.phys.cohesionBroken]
        if self._tmpl is None:
            ph = live[0].phys
            self._tmpl = (ph.normalAdhesion, ph.shearAdhesion, ph.fragile, ph.unpMax)
        ij = np.array([(b.id1, b.id2) for b in live])
        tri = self.triangles(ij)
        if not len(tri):
            return
        pos = np.array([tuple(O.bodies[k].state.pos) for k in range(n)])[:, [0, 2]]
        va, vb, vc = tri[:, 3], tri[:, 4], tri[:, 5]
        edge = tri[:, :3].ravel()                                   # ab, bc, ca per triangle
        opp = np.column_stack([vc, va, vb]).ravel()                 # the vertex opposite each edge
        e1 = np.column_stack([va, vb, vc]).ravel()
        e2 = np.column_stack([vb, vc, va]).ravel()
        u, w = pos[e1] - pos[opp], pos[e2] - pos[opp]
        ang = np.arctan2(np.abs(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]), (u * w).sum(1))
        cnt = np.bincount(edge, minlength=len(live))
        tot = np.bincount(edge, weights=ang, minlength=len(live))
        cand = np.nonzero((cnt == 2) & (tot > math.pi + self.flip_angle))[0]
        if not len(cand):
            return
        order = np.argsort(edge, kind="stable")
        first = np.searchsorted(edge[order], cand)
        used = set()
        bonded = set(map(tuple, ij.tolist()))
        pair = {(min(p, q), max(p, q)): m for m, (p, q) in enumerate(ij.tolist())}
        L = self.rest_ref - np.array([b.phys.unp for b in live])     # rest lengths
        for k in cand[np.argsort(-tot[cand], kind="stable")]:
            f0 = first[np.searchsorted(cand, k)]
            s0, s1 = order[f0], order[f0 + 1]
            t0, t1 = s0 // 3, s1 // 3
            if t0 in used or t1 in used:
                continue
            A, B = int(e1[s0]), int(e2[s0])
            C, D = int(opp[s0]), int(opp[s1])
            if (min(C, D), max(C, D)) in bonded or live[k].geom.penetrationDepth >= 0:
                continue                            # (AB touching: erasing it would drop a contact force)
            # convex quadrilateral: A and B on opposite sides of CD
            cd = pos[D] - pos[C]
            sa = cd[0] * (pos[A] - pos[C])[1] - cd[1] * (pos[A] - pos[C])[0]
            sb = cd[0] * (pos[B] - pos[C])[1] - cd[1] * (pos[B] - pos[C])[0]
            if sa * sb >= 0:
                continue
            i = O.interactions[C, D] if O.interactions.has(C, D) else None
            if i is not None and i.isReal and i.geom.penetrationDepth >= 0:
                i.phys.initCohesion = True          # touching: refreeze as a touching pair does
            else:
                if i is None or not i.isReal:
                    i = utils.createInteraction(C, D)
                ph = i.phys
                ph.cohesionBroken = False
                ph.unp = i.geom.penetrationDepth
                ph.normalAdhesion, ph.shearAdhesion, ph.fragile, ph.unpMax = self._tmpl
                ph.shearForce = (0.0, 0.0, 0.0)
            ab = (live[k].id1, live[k].id2)
            self._split_ref(A, B, C, D, L[k], L[pair[(min(A, C), max(A, C))]], L[pair[(min(A, D), max(A, D))]],
                            L[pair[(min(B, C), max(B, C))]], L[pair[(min(B, D), max(B, D))]],
                            float(np.hypot(*cd)))
            # AB's spheres are apart: erase the pair (a broken pair keeps its rest length and would
            # push as a contact between separated spheres, and refreeze across CD)
            O.interactions.erase(*ab)
            self._unp.pop(ab, None)
            used.update((t0, t1))
            bonded.add((min(C, D), max(C, D)))
            self.flipped += 1

    def _split_ref(self, A, B, C, D, ab, ac, ad, bc, bd, cd):
        """A flip replaces triangles ABC and ABD by ACD and BCD (same quadrilateral): their
        reference areas are shared out in proportion to the new triangles' rest areas, so A's and
        B's rest-area ratios (keep_area) are unchanged by the flip and C and D take the
        quadrilateral's (each had only one of the old triangles).  Without this, a
        particle's ratio (its mean triangle area over a0) jumps with the new triangle sizes
        (measured: 1.8 % at the first flip of the Fig. 4 block), and keep_area turns the jump
        into rest-length changes that load the neighbours' bonds 15 times their force."""
        a0 = self.area0
        ref = self._tri_ref.pop(tuple(sorted((A, B, C))), a0) + self._tri_ref.pop(tuple(sorted((A, B, D))), a0)
        s1, s2 = float(heron(ac, ad, cd)), float(heron(bc, bd, cd))
        w = s1 / (s1 + s2) if s1 + s2 > 0 else 0.5
        self._tri_ref[tuple(sorted((A, C, D)))] = ref * w
        self._tri_ref[tuple(sorted((B, C, D)))] = ref * (1.0 - w)
        self._tri_key = None                     # the reference areas changed: rebuild the cache

    @property
    def area0(self):
        """Rest area of a triangle of the undeformed lattice, a^2 sqrt(3)/4 [m^2]."""
        return math.sqrt(3.0) / 4.0 * self.a ** 2

    def triangles(self, ij):
        """Bonded triangles (T, 6): bond indices of edges ab, bc, ca, then vertices a, b, c; cached."""
        key = (len(ij), hash(ij.tobytes()))
        if key != self._tri_key:
            idx = {}
            nb = [set() for _ in range(self.n)]
            for k, (i, j) in enumerate(ij.tolist()):
                idx[(i, j)] = idx[(j, i)] = k
                nb[i].add(j)
                nb[j].add(i)
            tri = []
            for k, (i, j) in enumerate(ij.tolist()):
                for m in nb[i] & nb[j]:
                    if m > i and m > j:          # each triangle once, from its edge opposite the top vertex
                        tri.append((k, idx[(j, m)], idx[(m, i)], i, j, m))
            self._tri_key, self._tri = key, np.array(tri, dtype=np.int64).reshape(-1, 6)
            if self._tri_ref:
                a0 = self.area0
                self._tri_area0 = np.array([self._tri_ref.get(tuple(sorted(t[3:])), a0) for t in tri]
                                           if len(tri) else [])
        return self._tri

    def keep_area(self, ij, unp_new, hit):
        """``relax_volume=area`` (2D): incompressibility at finite strain.  The rest lengths
        L0 = 2R - unp of every bonded triangle give its rest area (Heron); each particle's mean
        triangle area relative to the undeformed lattice's a^2 sqrt(3)/4 is r_i, and each bond
        (i, j) melted in this pass is scaled by (r_i r_j)^(-1/4) (the factor that would restore
        the area if every bond were scaled), so the rest area relaxes back as fast as the bonds
        melt.  The linear trace removal keeps the sum of bond stretches instead, which at strains
        of order 0.1 compacts a spreading block (measured: -25 % area in its lower third after
        3 yr).  Scaling every bond at every pass instead injects energy and went unstable
        (measured: blow-up at t = 360 s in the a = 3 m Fig. 4 block).
        """
        tri = self.triangles(ij)
        if not len(tri):
            return unp_new
        L = self.rest_ref - unp_new
        ratio = self.area_ratios(tri, L)
        f = np.ones(len(L))
        f[hit] = (ratio[ij[hit, 0]] * ratio[ij[hit, 1]]) ** -0.25
        if self.flip_angle > 0:
            f[hit] = np.clip(f[hit], 1.0 - AREA_STEP_MAX, 1.0 + AREA_STEP_MAX)
        return self.rest_ref - L * f

    def area_ratios(self, tri, L):
        """Each particle's rest-area ratio r_i: the rest areas (Heron, from the rest lengths L) of
        its bonded triangles over their reference areas (a0 = a^2 sqrt(3)/4 each; flipped
        triangles carry their own, see _split_ref); 1 for a particle in no triangle."""
        area = heron(L[tri[:, 0]], L[tri[:, 1]], L[tri[:, 2]])
        verts = tri[:, 3:]
        n = self.n
        cnt = np.bincount(verts.ravel(), minlength=n)
        tot = np.bincount(verts.ravel(), weights=np.repeat(area, 3), minlength=n)
        a0 = self.area0
        if self._tri_ref:       # flipped triangles: their own reference areas (see _split_ref)
            ref = np.bincount(verts.ravel(), weights=np.repeat(self._tri_area0, 3), minlength=n)
            ratio = np.where(cnt > 0, tot / np.where(cnt > 0, ref, 1.0), 1.0)
        else:
            ratio = np.where(cnt > 0, tot / np.maximum(cnt, 1) / a0, 1.0)
        return np.maximum(ratio, 0.25)          # degenerate triangles: bounded correction per pass

    # -- checkpoint state --------------------------------------------------------
    def state(self):
        return {"rng": self.rng.bit_generator.state, "t_last": self.t_last, "melted": self.melted,
                "exchanged": self.exchanged, "fractured": self.fractured, "flipped": self.flipped,
                "tri_ref": [[*k, v] for k, v in self._tri_ref.items()],
                "unp": [[a, b, u] for (a, b), u in self._unp.items()],
                "refrozen": self.refrozen, "passes": self.passes, "loose": self.loose,
                "last_max_lam_dt": getattr(self, "last_max_lam_dt", 0.0), "max_lam_dt": self.max_lam_dt}

    def set_state(self, s):
        self.rng.bit_generator.state = s["rng"]
        self.t_last, self.melted, self.refrozen, self.passes = s["t_last"], s["melted"], s["refrozen"], s["passes"]
        self.loose, self.last_max_lam_dt, self.max_lam_dt = s["loose"], s["last_max_lam_dt"], s["max_lam_dt"]
        self.exchanged = s.get("exchanged", 0)
        self.fractured = s.get("fractured", 0)
        self.flipped = s.get("flipped", 0)
        self._tri_ref = {(int(p), int(q), int(r)): float(v) for p, q, r, v in s.get("tri_ref", [])}
        self._tri_key = None
        self._unp = {(int(a), int(b)): float(u) for a, b, u in s.get("unp", [])}

    def measure(self):
        return {"melted": self.melted, "refrozen": self.refrozen, "loose": self.loose, "exchanged": self.exchanged,
                "flipped": self.flipped,
                "fractured": self.fractured,
                "lambda_dt_max": getattr(self, "last_max_lam_dt", 0.0)}

    def report(self):
        return {"A_requested": self.A, "A_raw": self.A_raw, "lattice_constant_c": self.c,
                "bond_volume_m3": self.V, "K": self.K, "refreeze_rate": self.refreeze_rate,
                "relax_volume": self.volume, "relax_break_stretch": self.break_stretch,
                "relax_flip": self.flip_angle, "flipped": self.flipped,
                "creep_fracture": self.fracture, "fractured": self.fractured, "melted": self.melted,
                "passes": self.passes, "wall_per_pass_s": self.wall / max(1, self.passes),
                "max_lambda_dt": self.max_lam_dt}


def make_ductile(O, n):
    """Switch YADE's fragility off for the ice: its material (bonds made later: refreezing)
    and every bond between the first n bodies; unpMax = 0 erases a broken pair once apart."""
    for m in O.materials:
        if getattr(m, "label", "") == ICE_LABEL:
            m.fragile = False
    for i in O.interactions:
        if i.isReal and i.id1 < n and i.id2 < n:
            i.phys.fragile = False
            i.phys.unpMax = 0.0


def engine(sim):
    """The creep engine of the scene's creep parameters: a PyRunner every ``melt_period`` steps,
    placed after the integrator (the options were checked by engines/run/checks.py before the
    run started)."""
    v = sim.vals
    A, fracture = v["A"], v.get("creep_fracture", "pass")
    if fracture == "pass":
        make_ductile(sim.O, sim.setup.packing.n)
    c = Creep(sim, A, v["melt_period"], v["refreeze_rate"], melt=v["melt"], mode=v["creep_mode"], seed=v["seed"],
              melt_mode=v["melt_mode"], volume=v.get("relax_volume", "linear"),
              break_stretch=v.get("relax_break_stretch", 0.0), fracture=fracture, flip=v.get("relax_flip", 0.0))
    runner = sim.py_engine(c)
    scale = A / v["A_phys"]
    sim.runner.measures.append(lambda: {**c.measure(), "t_phys": sim.O.time * scale})
    sim.runner.info["creep"] = c.report()
    sim.runner.info["time_scale_A_sim_over_A_phys"] = scale
    return runner
