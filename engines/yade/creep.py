"""Viscous creep by random melting and refreezing of bonds (paper Sect. 2): the engine on
YADE's scene.  The maths (melt probabilities, relax algebra, areas, triangulation, flips,
fracture criteria) are functions of numpy arrays in engines/model/creep.py; this module
gathers the arrays from O.interactions and O.bodies, calls them and writes the results back.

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
  particle's bonded-triangle rest area instead of the linear trace (finite strain);
  ``relax_break_stretch`` > 0 breaks a melted bond that would rest longer than
  a (1 + relax_break_stretch) between separated spheres (neighbour exchange);
  ``relax_flip`` > 0 (2D) re-triangulates the bonds by Delaunay flips as the lattice
  deforms (Creep.flip).  ``melt_mode=break``: the bond is broken as in a failure (the paper's
  literal rule); it can refreeze only while the pair still touches.
* every touching pair without a bond refreezes with probability
  1 - exp(-lambda_f Dt): it becomes a bond again on the next step
  (``initCohesion``), keeping its current contact force and shear force, with the
  bending and twist references reset to the current orientation.

This gives strain rates eps_dot ~ lambda sigma / E ~ A sigma^3 (Glen's law) up to a
lattice constant c = A_measured / A_raw, measured by the glen_creep sweep and
stored in data/calibration.json (read through engines/model/calibration.py);
``creep_mode=calibrated`` uses A_raw = A / c so that a run gets the A it asks for,
``raw`` uses A_raw = A.

Fracture (``creep_fracture``).  YADE 2023.02a erases a fragile bond that fails in tension even
while its spheres overlap, and the collider recreates the pair as a fresh contact without the
crept bond's rest overlap ``unp``, which then repels with kn times the whole overlap
(tests/test_creep_fracture.py).  With ``creep_fracture=pass`` (default) the engine switches
YADE's fragility off for the ice (material and bonds, make_ductile): a bond at its strength
yields (force held at the strength) and this engine breaks it at its next pass with YADE's
criteria (engines/model/creep.py fracture_mask); broken pairs keep their rest overlap, take no
tension, and are erased by YADE once their spheres have separated (``unpMax`` = 0).  Fracture
then lags by up to K steps, and a shear slip that unloads before the pass is not caught.
``creep_fracture=law`` keeps YADE's fragile bonds.

Reading (``creep_read``).  ``yade``: every pass reads each bond's overlap, rest overlap,
shear force and moments from O.interactions (6-16 us a bond).  ``kinematic`` (2D, pass mode):
the engine owns the bond arrays and computes those forces from the particles' positions and
angles (_kinematic_step), reading YADE again every ``creep_sync`` passes (_sync).  ``auto`` (default):
kinematic where it is implemented (read_mode).

Random numbers come from the engine's own seeded numpy generator, drawn once per bond per pass
for melting and once per loose pair for refreezing, in O.interactions' order; its state is
saved with checkpoints, so a restarted run draws the same numbers.
"""
import sys
import time

import numpy as np

from ..model import calibration
from ..model import creep as model
from ..model.creep import AREA_STEP_MAX, CREEP_RATIO_CAP, LAMBDA_DT_WARN, QUASI_STATIC_WARN  # bounds of the maths, defined there
from .block import ICE_LABEL, break_bond, particle_angles_2d, particle_positions


class Creep:
    """The creep engine on YADE's scene ``O``: every pass gathers the ice's bonds (interactions
    between the first ``n`` bodies) into arrays, calls engines/model/creep.py and writes the new
    bond states back.  Keeps the counters, the random generator and the per-bond memory (rest
    overlaps after the last pass, flipped triangles' reference areas) that checkpoints save.

    O: YADE's Omega; n: ice particles (bodies 0..n-1); a: lattice spacing [m]; dim: 2 or 3;
    rest_ref: 2R [m] (a bond's rest length is rest_ref - unp); stiffness: (kn, ks, kr, ktw) of a
    bond [N/m, N/m, N m/rad, N m/rad]; E: Young's modulus [Pa]; V: volume one bond stands for
    [m^3]; A: Glen's A asked for [Pa^-3 s^-1]; c: the lattice constant (A_raw = A / c); K: steps
    between passes (with lambda_dt > 0 the longest; the period then adapts, see model.next_period);
    refreeze_rate [1/s]; the other options as the run parameters melt, melt_mode, relax_volume
    (volume), relax_break_stretch, creep_fracture, relax_flip, melt_lambda_dt (lambda_dt)."""
    name = "creep"

    def __init__(self, O, n, a, dim, rest_ref, stiffness, E, V, A, K, refreeze_rate, c=1.0, melt=True, seed=1,
                 melt_mode="relax", volume="linear", break_stretch=0.0, fracture="pass", flip=0.0, lambda_dt=0.0,
                 energy="full", t_elastic=0.0, read="yade", sync=50):
        self.O = O
        self.n = n
        self.kn, self.ks, self.kr, self.ktw = stiffness
        self.V = V
        self.A = A
        self.c = c
        self.A_raw = A / c
        self.E = E
        self.coef = model.creep_coefficient(self.A_raw, E, V)
        self.lambda_dt = lambda_dt      # > 0: the period adapts to lambda_max K dt = this (model.next_period)
        self.K_max = K
        self.K = 1 if lambda_dt > 0 else K  # (adaptive: from one step, doubling while the rates are low)
        self.refreeze_rate = refreeze_rate
        self.melt = melt
        self.melt_mode = melt_mode
        self.energy = energy            # full | deviatoric: the normal stretch of the melt rate (model.deviatoric_stretch)
        self.rest_ref = rest_ref
        self.volume = volume            # relax: how the volumetric part is kept (linear | area | isotropic)
        self.break_stretch = break_stretch  # relax: a melted bond resting beyond a(1 + this) breaks (0: never)
        self.exchanged = 0
        self.flip_angle = flip          # relax: Delaunay flip hysteresis [rad] (0: no flips)
        self.flipped = 0
        self._tmpl = None               # (normalAdhesion, shearAdhesion, fragile, unpMax) of an intact bond, for flips
        self.fracture = fracture        # pass: this engine breaks bonds at their strength; law: YADE's fragile bonds
        self.fractured = 0              # bonds this engine broke at their strength
        self._unp = {}                  # (id1, id2) -> unp of every intact bond after the last pass
        self._strengths = {}            # read pass: (id1, id2) -> (normalAdhesion, shearAdhesion, tan friction)
        #                                 of an intact bond, read once; forgotten when this engine breaks, refreezes,
        #                                 creates or erases the bond (nothing else changes them in pass mode);
        #                                 the kinematic pass keeps them in its own arrays and leaves this empty
        self._tri_key, self._tri, self._tri_area0 = None, None, None
        self._tri_ref = {}              # with flips: (p, q, r) sorted -> reference area [m^2] (else a0)
        self.a = a
        self.dim = dim
        self.area0 = model.lattice_triangle_area(a)
        self.rng = np.random.default_rng([seed, 0x6372656570])
        self.t_last = O.time
        self.melted = 0
        self.refrozen = 0
        self.passes = 0
        self.wall = 0.0
        self.max_lam_dt = 0.0      # largest lambda*Dt of any bond in any pass (accuracy needs << 1)
        self.last_max_lam_dt = 0.0
        self.loose = 0             # touching unbonded pairs at the last pass
        self.warned = False
        self.period_changes = 0    # changes of the adaptive period so far
        self.last_lam_w_dt = 0.0   # melt-weighted rate times Dt of the last pass (adaptive period)
        self.t_elastic = t_elastic  # the block's elastic response time L / c_p [s] (0: not checked)
        self.lam_w_avg = 0.0       # moving average of the melt-weighted rate over passes [1/s]
        self.creep_ratio = CREEP_RATIO_CAP  # creep time 1 / lam_w_avg over t_elastic [-]
        self.quasi_warned = False
        self.read = read                # yade: read every bond from YADE each pass; kinematic: see _kinematic_step
        self.sync_every = sync          # kinematic: passes between reads of YADE's bonds (_sync)
        self._kin = None                # kinematic: the bond arrays this engine owns (None: read them at the next pass)
        self._states = [O.bodies[b].state for b in range(n)] if read == "kinematic" else None
        self.syncs = 0
        self.refreeze_scans = 0         # kinematic: refreezing scans between syncs (_refreeze_scan)
        self.sync_wall = 0.0
        self.writes = 0                 # bonds written to YADE by relax (rest overlaps, refreezes)
        self.erased = 0                 # kinematic: bonds found erased by YADE between syncs

    @classmethod
    def from_sim(cls, sim, **options):
        """The engine of a scene: packing, micro parameters, E and the initial bond count from
        ``sim``; A and the options (see the class) from the caller."""
        pk, mp = sim.setup.packing, sim.setup.micro
        mode = options.pop("mode", "calibrated")
        # calibrated: the constant exists (engines/run/checks.py refused the run otherwise)
        c = (calibration.creep_constant(pk.dim, options.get("energy", "full"), sim.vals.get("porosity", 0.0))
             if mode == "calibrated" else 1.0)
        V = pk.cell_volume * pk.n / max(1, sim.runner.info["bonds_initial"])
        c_p = sim.runner.info.get("p_wave_speed")
        t_el = max(pk.size) / c_p if c_p else 0.0
        return cls(sim.O, pk.n, pk.a, pk.dim, 2.0 * mp.radius, (mp.kn, mp.ks, mp.kr, mp.ktw), sim.vals["E"], V,
                   c=c, t_elastic=t_el, **options)

    # -- one pass ------------------------------------------------------------------
    def step(self):
        """One pass over the time since the last: fracture (pass mode), melting (break or relax),
        flips, refreezing of loose touching pairs."""
        t0 = time.perf_counter()
        O = self.O
        dt = O.time - self.t_last
        self.t_last = O.time
        if dt <= 0:
            return
        if self.read == "kinematic":
            self._kinematic_step(dt)
            self.passes += 1
            self.wall += time.perf_counter() - t0
            return
        n = self.n
        check = self.fracture == "pass"
        intact, loose, ids = [], [], []
        pen, unp, fn2, fs2, mb2, mt2 = [], [], [], [], [], []
        nadh, sadh, tanf, prev = [], [], [], []
        old = self._unp
        for i, id1, id2, ph in self._scan(loose):
            intact.append(i)
            ids.append((id1, id2))
            pen.append(i.geom.penetrationDepth)
            unp.append(ph.unp)
            fs2.append(ph.shearForce.squaredNorm())
            if check:
                st = self._strength(id1, id2, ph)
                nadh.append(st[0])
                sadh.append(st[1])
                tanf.append(st[2])
                prev.append(old.get((id1, id2), np.nan))
            if self.melt:
                mb2.append(ph.moment_bending.squaredNorm())
                if self.dim == 3:         # in 2D the twist is exactly 0 (rotations about y, bonds in x-z)
                    mt2.append(ph.moment_twist.squaredNorm())
        pen, unp, fs2 = np.array(pen, dtype=float), np.array(unp, dtype=float), np.array(fs2, dtype=float)
        if self.melt:
            # |normalForce|^2 of YADE's law, kn (pen - unp) along the unit normal, without reading the
            # Vector3 (2 us a bond): equal to its squaredNorm within an ulp of |normal|^2 = 1
            fn2 = (self.kn * (pen - unp)) ** 2
            if self.dim == 2:
                mt2 = np.zeros(len(pen))
        keep = np.arange(len(intact))
        if check:
            broken = model.fracture_mask(pen, unp, fs2, nadh, sadh, tanf, prev, self.kn, 1e-12 * self.a)
            for k in np.nonzero(broken)[0]:
                break_bond(intact[k])
                self._forget(*ids[k])
            self.fractured += int(broken.sum())
            keep = np.nonzero(~broken)[0]
        # the rest overlaps after this pass, for the next pass's yield criterion (pass mode only)
        self._unp = {ids[k]: float(unp[k]) for k in keep} if check else {}
        bonds = [intact[k] for k in keep] if self.melt else []
        # the bonds' ids, rest overlaps and overlaps, kept up to date through the pass for the flips
        ij = np.array(ids, dtype=np.int64).reshape(-1, 2)[keep]
        unp_b, pen_b, alive = unp[keep], pen[keep], np.ones(len(keep), bool)
        lam_w, hit = 0.0, keep[:0]
        if bonds:
            fn2_b = None if self.energy == "deviatoric" else fn2[keep]
            unp_b, gone, hit, lam_w = self._melt(bonds, ij, unp_b, pen_b, fn2_b, fs2[keep], np.array(mb2)[keep],
                                                 np.asarray(mt2, dtype=float)[keep], dt)
            alive[gone] = False
        if self.lambda_dt > 0:
            self.last_lam_w_dt = lam_w * dt
            self.set_period(model.next_period(self.K, self.K_max, lam_w, O.dt, self.lambda_dt))
        if self.flip_angle > 0 and bonds:
            self.flip(bonds, ij, unp_b, pen_b, alive)
        if self.refreeze_rate > 0 and loose:
            pf = model.refreeze_probability(self.refreeze_rate, dt)
            hit = np.nonzero(self.rng.random(len(loose)) < pf)[0]
            for k in hit:
                loose[k].phys.initCohesion = True
                self._forget(loose[k].id1, loose[k].id2)
            self.refrozen += len(hit)
        self.loose = len(loose)
        self.passes += 1
        self.wall += time.perf_counter() - t0

    def _melt(self, bonds, ij, unp, pen, fn2, fs2, mb2, mt2, dt, phys=None):
        """Melting over Dt = ``dt`` of the intact ``bonds`` (body ids ``ij``, rest overlaps ``unp`` and
        overlaps ``pen`` [m], squared forces [N^2] and moments [(N m)^2]; ``fn2`` None: the deviatoric
        normal force).  Breaks (melt_mode=break) or relaxes the melted ones.  Returns the rest overlaps
        after the pass, the indices of the bonds that broke, those that melted, and the melt-weighted
        rate [1/s]."""
        if fn2 is None:                    # (pen - unp = -a stretch; the local mean strain taken out)
            fn2 = (self.kn * self.a * model.deviatoric_stretch(ij, (unp - pen) / self.a, self.n)) ** 2
        energy = model.bond_energy(fn2, fs2, mb2, mt2, self.kn, self.ks, self.kr, self.ktw)
        lam = model.melt_rates(energy, self.coef)
        self.last_max_lam_dt = float(lam.max() * dt)
        self.max_lam_dt = max(self.max_lam_dt, self.last_max_lam_dt)
        # fixed K: the largest bond's lambda Dt; adaptive K: the melt-weighted one (a few extreme
        # bonds set no period, see model.melt_weighted_rate)
        lam_w = model.melt_weighted_rate(lam)
        coarse = lam_w * dt if self.lambda_dt > 0 else self.last_max_lam_dt
        if coarse > LAMBDA_DT_WARN and not self.warned:
            self.warned = True
            what = "melt-weighted lambda*Dt" if self.lambda_dt > 0 else "lambda*K*dt"
            fix = "lower melt_lambda_dt" if self.lambda_dt > 0 else "lower melt_period"
            print(f"warning: creep pass too coarse at t={self.O.time:.4g} s: {what} = "
                  f"{coarse:.2f} > {LAMBDA_DT_WARN} (melting under-counted); {fix}", file=sys.stderr)
        p = model.melt_probability(lam, dt)
        hit = np.nonzero(self.rng.random(len(bonds)) < p)[0]
        gone = hit[:0]
        if self.melt_mode == "break":
            for k in hit:
                break_bond(bonds[k])
                self._forget(*ij[k])
            gone = hit
        elif len(hit):
            unp, gone = self.relax(bonds, hit, unp, pen, ij, phys)
        self.melted += len(hit)
        self.check_quasi_static(lam_w)
        return unp, gone, hit, lam_w

    # -- the kinematic pass (creep_read=kinematic, 2D) ------------------------------
    def _angles(self):
        """The particles' current rotation angles about y [rad] (2D)."""
        return particle_angles_2d(self._states)

    def _lagged(self, bodies, pos, th):
        """Positions (x, z) [m] and angles [rad] of ``bodies`` one step back: the state YADE's last
        interaction loop saw (the pass runs after the integrator; x_prev = x - v dt, th_prev = th - w dt)."""
        st = [self._states[b] for b in bodies]
        v = np.array([(u[0], u[2]) for u in (s.vel for s in st)]).reshape(-1, 2)
        w = np.array([s.angVel[1] for s in st])
        return pos[bodies] - v * self.O.dt, th[bodies] - w * self.O.dt

    def _sync(self):
        """Read the ice's bonds from YADE (as the read path does) into the arrays that the kinematic
        pass owns, with reference states chosen so that the shadow forces equal YADE's: shear
        displacement and bond angle at the previous step's positions (what YADE's shear force
        refers to), the bending reference from YADE's moment.  A bond whose rest overlap YADE lowered
        since the engine set it yielded in tension and breaks (the read path's rule); touching
        unbonded pairs refreeze over the time since the last sync."""
        t0 = time.perf_counter()
        O, n = self.O, self.n
        owned = {}
        if self._kin is not None:
            owned = dict(zip(map(tuple, self._kin["ij"].tolist()), self._kin["unp"].tolist()))
        bonds, phys, ids, unp, fsv, mby, loose, strength, made = [], [], [], [], [], [], [], [], []
        for i, id1, id2, ph in self._scan(loose):
            u = ph.unp
            if u < owned.get((id1, id2), u) - 1e-12 * self.a:     # YADE lowered it: a tensile yield
                break_bond(i)             # (loose from the next sync on, as in the read path)
                self._forget(id1, id2)
                self.fractured += 1
                continue
            bonds.append(i)
            phys.append(ph)
            made.append(i.iterMadeReal)
            ids.append((id1, id2))
            unp.append(u)
            f = ph.shearForce
            fsv.append((f[0], f[2]))
            mby.append(ph.moment_bending[1])
            # (read, not cached: a cache must forget every refrozen bond, 1.3 ms a pass on the slope, more
            # than reading all strengths once per sync)
            strength.append((ph.normalAdhesion, ph.shearAdhesion, ph.tangensOfFrictionAngle))
        ij = np.array(ids, dtype=np.int64).reshape(-1, 2)
        pos = particle_positions(n)[:, [0, 2]]
        th = self._angles()
        R = self.rest_ref / 2.0
        k = {"bonds": _objects(bonds), "phys": _objects(phys), "made": np.array(made, dtype=np.int64), "ij": ij,
             "unp": np.array(unp, dtype=float), "r1": np.full(len(ij), R),
             "r2": np.full(len(ij), R), "refresh": np.arange(0)}
        st = np.array(strength, dtype=float).reshape(-1, 3)
        k["nadh"], k["sadh"], k["tanf"] = st[:, 0].copy(), st[:, 1].copy(), st[:, 2].copy()
        self._kin = k
        self._set_refs(np.arange(len(ij)), pos, th, np.array(fsv, dtype=float).reshape(-1, 2),
                       np.array(mby, dtype=float))
        self._refreeze(loose, pos, th)
        self._since_sync = 0
        self.syncs += 1
        self.sync_wall += time.perf_counter() - t0

    def _refreeze(self, loose, pos=None, th=None):
        """Refreeze the touching unbonded ice pairs ``loose`` over the time since the last refreezing
        (``_t_sync``) and add them to the owned arrays; ``pos``, ``th``: the particles' positions and
        angles (read here if None and a pair refreezes)."""
        O = self.O
        self.loose = len(loose)
        if self.refreeze_rate > 0 and loose:
            pf = model.refreeze_probability(self.refreeze_rate, O.time - self._t_sync)
            hit = np.nonzero(self.rng.random(len(loose)) < pf)[0]
            new = [loose[h] for h in hit]
            for i in new:
                i.phys.initCohesion = True
                self._forget(i.id1, i.id2)
            self.refrozen += len(new)
            if new:         # bonds from the next step on, with the unp and shear force they have now
                if pos is None:
                    pos, th = particle_positions(self.n)[:, [0, 2]], self._angles()
                ph = [i.phys for i in new]
                add = np.array([(i.id1, i.id2) for i in new], dtype=np.int64)
                self._append(new, add, np.array([p.unp for p in ph]), pos, th,
                             np.array([(p.shearForce[0], p.shearForce[2]) for p in ph]), None)
        self._t_sync = O.time

    def _refreeze_scan(self):
        """Refreezing between syncs, when it is due (REFREEZE_DT_MAX) but a sync is not: a scan of
        O.interactions for the touching unbonded ice pairs alone, which reads no intact bond's
        forces (a sync costs ~14x more; a scene with a fast lambda_f, spreading.py's 1/s, would
        otherwise sync at every pass)."""
        t0 = time.perf_counter()
        n = self.n
        loose = [i for i in self.O.interactions if i.isReal and i.id1 < n and i.id2 < n and i.phys.cohesionBroken]
        self._refreeze(loose)
        self.refreeze_scans += 1
        self.sync_wall += time.perf_counter() - t0

    def _set_refs(self, idx, pos, th, fs, mb):
        """Reference states of the bonds ``idx`` such that the shadow shear force equals ``fs``
        ((x, z) [N], YADE's at the previous step) and the bending moment equals ``mb`` (y [N m]; None:
        a bending reference reset now, as YADE's initRotations does at the next step)."""
        k = self._kin
        ij = k["ij"][idx]
        bodies = np.unique(ij)
        lag_pos, lag_th = self._lagged(bodies, pos, th)
        P, T = pos.copy(), th.copy()
        P[bodies], T[bodies] = lag_pos, lag_th
        _, phi, tan = model.bond_frame_2d(ij, P)
        k.setdefault("us_ref", np.zeros(len(k["ij"])))
        for name in ("phi_ref", "th1_ref", "th2_ref", "beta_ref"):
            k.setdefault(name, np.zeros(len(k["ij"])))
        k["us_ref"][idx] = -np.einsum("ij,ij->i", fs, tan) / self.ks     # YADE: F_s = -ks u_s
        k["phi_ref"][idx] = phi
        k["th1_ref"][idx], k["th2_ref"][idx] = T[ij[:, 0]], T[ij[:, 1]]
        if mb is None:
            k["beta_ref"][idx] = th[ij[:, 0]] - th[ij[:, 1]]
        else:
            k["beta_ref"][idx] = T[ij[:, 0]] - T[ij[:, 1]] - mb / self.kr

    def _append(self, bonds, ij, unp, pos, th, fs, mb):
        """Add bonds to the owned arrays (refrozen pairs), their strengths read at the next pass."""
        k = self._kin
        m0 = len(k["ij"])
        k["bonds"] = np.concatenate([k["bonds"], _objects(bonds)])
        k["phys"] = np.concatenate([k["phys"], _objects([b.phys for b in bonds])])
        k["ij"] = np.vstack([k["ij"], ij])
        k["made"] = np.concatenate([k["made"], [b.iterMadeReal for b in bonds]]).astype(np.int64)
        k["unp"] = np.concatenate([k["unp"], unp])
        for name in ("r1", "r2"):
            k[name] = np.concatenate([k[name], np.full(len(ij), self.rest_ref / 2.0)])
        for name in ("nadh", "sadh", "tanf", "us_ref", "phi_ref", "th1_ref", "th2_ref", "beta_ref"):
            k[name] = np.concatenate([k[name], np.zeros(len(ij))])
        idx = np.arange(m0, m0 + len(ij))
        k["refresh"] = np.concatenate([k["refresh"], idx])
        self._set_refs(idx, pos, th, fs, mb)

    def _drop(self, mask):
        """Remove the bonds where ``mask`` is True from the owned arrays."""
        k = self._kin
        keep = np.nonzero(~mask)[0]
        remap = np.full(len(mask), -1)
        remap[keep] = np.arange(len(keep))
        for name, v in list(k.items()):
            if name != "refresh":
                k[name] = v[keep]
        r = remap[k["refresh"]]
        k["refresh"] = r[r >= 0]

    def _kinematic_step(self, dt):
        """One pass without reading the bonds from YADE (2D): overlaps, shear displacements and
        bending angles come from the particles' positions and angles (read in bulk and per body,
        0.2 us a bond) and the reference states that this engine owns; YADE objects are touched
        only for the bonds that break, melt or refreeze.  Every ``sync_every`` passes (and after a
        flip or a restart) _sync reads YADE's bonds again: it catches what YADE changed (tensile
        yields), refreezes loose pairs, and resets the references (the shadow forces agree with
        YADE's to 1e-6 of the largest shear force, tests/test_creep_kinematic.py); between syncs,
        loose pairs whose refreezing is due are found by _refreeze_scan."""
        late = self.refreeze_rate * (self.O.time - getattr(self, "_t_sync", self.O.time)) > REFREEZE_DT_MAX
        if self._kin is None or self._since_sync >= self.sync_every:
            if self._kin is None and not hasattr(self, "_t_sync"):
                self._t_sync = self.t_last - dt
            self._sync()
        elif late:
            self._refreeze_scan()
        k = self._kin
        for j in k["refresh"].tolist():              # (re)set by YADE at the step after the change
            ph = k["phys"][j]
            if ph is not None:
                k["nadh"][j], k["sadh"][j], k["tanf"][j] = ph.normalAdhesion, ph.shearAdhesion, ph.tangensOfFrictionAngle
        k["refresh"] = k["refresh"][:0]
        # a bond that YADE erased (a tensile yield past unpMax) is no longer real, or real again as a
        # fresh contact made at another step: it leaves the arrays, as it leaves the read path's scan
        made = np.fromiter((i.iterMadeReal for i in k["bonds"]), np.int64, len(k["bonds"]))
        gone = made != k["made"]
        if gone.any():
            for j in np.nonzero(gone)[0]:
                self._forget(*k["ij"][j])
            self._drop(gone)
            self.erased += int(gone.sum())
        n = self.n
        pos = particle_positions(n)[:, [0, 2]]
        th = self._angles()
        ij = k["ij"]
        dist, phi, _ = model.bond_frame_2d(ij, pos)
        th1, th2 = th[ij[:, 0]], th[ij[:, 1]]
        pen = k["r1"] + k["r2"] - dist
        us = model.shear_displacement_2d(k["us_ref"], phi, k["phi_ref"], th1, k["th1_ref"], th2, k["th2_ref"],
                                         k["r1"], k["r2"])
        fs2 = (self.ks * us) ** 2
        mb2 = (self.kr * model.bending_angle_2d(th1, th2, k["beta_ref"])) ** 2
        unp = k["unp"]
        broken = model.fracture_mask(pen, unp, fs2, k["nadh"], k["sadh"], k["tanf"], np.full(len(ij), np.nan),
                                     self.kn, 1e-12 * self.a)
        for j in np.nonzero(broken)[0]:
            i = k["bonds"][j]
            if i.isReal:                          # (else YADE erased it after a tensile yield, as the read
                break_bond(i)                     # path sees it: gone, not counted)
                self.fractured += 1
            self._forget(*ij[j])
        if broken.any():
            self._drop(broken)
            keep = ~broken
            ij, pen, unp, fs2, mb2, th1, th2 = ij[keep], pen[keep], unp[keep], fs2[keep], mb2[keep], th1[keep], th2[keep]
        lam_w = 0.0
        if self.melt and len(ij):
            fn2 = None if self.energy == "deviatoric" else (self.kn * (pen - unp)) ** 2
            new, gone, hit, lam_w = self._melt(k["bonds"], ij, unp, pen, fn2, fs2, mb2, np.zeros(len(ij)), dt,
                                               k["phys"])
            k["unp"] = np.asarray(new, dtype=float)
            frozen = np.setdiff1d(hit, gone) if self.melt_mode == "relax" else hit[:0]
            if len(frozen):       # shear force set to 0 now (its increments refer to the previous step),
                #                   bending reference and strengths reset by YADE at the next step
                self._set_refs(frozen, pos, th, np.zeros((len(frozen), 2)), None)
                k["refresh"] = np.concatenate([k["refresh"], frozen])
            if len(gone):
                mask = np.zeros(len(ij), bool)
                mask[gone] = True
                self._drop(mask)
        if self.lambda_dt > 0:
            self.last_lam_w_dt = lam_w * dt
            self.set_period(model.next_period(self.K, self.K_max, lam_w, self.O.dt, self.lambda_dt))
        if self.flip_angle > 0 and len(k["ij"]):
            before = self.flipped
            self.flip(k["bonds"], k["ij"], k["unp"], k["r1"] + k["r2"] - model.bond_frame_2d(k["ij"], pos)[0],
                      np.ones(len(k["ij"]), bool))
            if self.flipped != before:
                self._kin = None            # the topology changed: read it again at the next pass
        self._since_sync += 1

    def check_quasi_static(self, lam_w):
        """Creep must be slow against the block's elastic response, or inertia and damping slow it:
        the creep time 1 / lam_w (moving average over passes, weight 0.1) over t_elastic; warns once
        below QUASI_STATIC_WARN after the first 20 passes."""
        self.lam_w_avg = lam_w if self.passes == 0 else 0.9 * self.lam_w_avg + 0.1 * lam_w
        if self.t_elastic <= 0 or self.lam_w_avg <= 0:
            return
        self.creep_ratio = min(CREEP_RATIO_CAP, 1.0 / (self.lam_w_avg * self.t_elastic))
        if self.passes >= 20 and self.creep_ratio < QUASI_STATIC_WARN and not self.quasi_warned:
            self.quasi_warned = True
            print(f"warning: creep outruns the block's elastic response at t={self.O.time:.4g} s: creep time "
                  f"1/lambda_w = {1.0 / self.lam_w_avg:.3g} s is {self.creep_ratio:.2g} x the elastic time "
                  f"L/c_p = {self.t_elastic:.3g} s (< {QUASI_STATIC_WARN:g}: inertia and damping slow the creep rate); "
                  f"lower A (slower simulated ice)", file=sys.stderr)

    def set_period(self, K):
        """Make K the period of this engine's PyRunner (the one labelled with its name; after a
        restart the checkpoint's scene brings it, with the period it had)."""
        if K == self.K:
            return
        self.K = K
        for e in self.O.engines:
            if getattr(e, "label", "") == self.name:
                e.iterPeriod = K
        self.period_changes += 1

    def _triangles(self, ij):
        """The bonded triangles of ``ij`` and their reference areas (None: a0 each), cached."""
        key = ij.tobytes()
        if key != self._tri_key:
            self._tri_key, self._tri = key, model.bonded_triangles(ij, self.n)
            self._tri_area0 = model.reference_areas(self._tri, self._tri_ref, self.area0) if self._tri_ref else None
        return self._tri, self._tri_area0

    def relax(self, bonds, hit, unp, pen, ij=None, phys=None):
        """Melt and refreeze the bonds ``bonds[hit]`` in relax mode: new rest overlaps from
        model.relax_rest_overlaps (and model.keep_area with ``relax_volume=area``), the neighbour
        exchange (model.exchange_mask) breaks the melted bonds that would rest too long, and the
        refrozen bonds lose their shear force and bending/twist references.  ``unp``, ``pen``:
        the bonds' rest overlaps and overlaps [m]; ``ij`` their body ids (read from YADE if None);
        ``phys`` their physics objects (read from the bonds if None).
        Returns the bonds' rest overlaps after the pass and the indices of the exchanged (broken) ones."""
        if ij is None:
            ij = np.array([(b.id1, b.id2) for b in bonds])
        new = model.relax_rest_overlaps(ij, hit, unp, pen, self.a, self.n, self.dim,
                                        remove_trace=self.volume == "linear")
        if self.volume == "isotropic":
            tri, ref = self._triangles(ij)
            new = model.keep_area_isotropic(ij, new, hit, tri, self.rest_ref, self.n, self.area0, ref)
        if self.volume == "area":
            tri, ref = self._triangles(ij)
            new = model.keep_area(ij, new, hit, tri, self.rest_ref, self.n, self.area0, ref,
                                  step_max=AREA_STEP_MAX if self.flip_angle > 0 else None)
        refreeze, broken = hit, hit[:0]
        if self.break_stretch > 0:
            # the spheres of an exchanged bond are apart: no force, no repulsion; they refreeze
            # at refreeze_rate once touching
            gone = model.exchange_mask(hit, new, pen, self.rest_ref, self.a, self.break_stretch)
            for k in hit[gone]:
                break_bond(bonds[k])
                self._forget(*ij[k])
            new[hit[gone]] = unp[hit[gone]]
            refreeze, broken = hit[~gone], hit[gone]
            self.exchanged += int(gone.sum())
        check = self.fracture == "pass" and self.read == "yade"
        if phys is None:
            phys = [b.phys for b in bonds]
        changed = np.nonzero(np.abs(new - unp) > 0)[0]
        for k, u in zip(changed.tolist(), new[changed].tolist()):
            ph = phys[k]
            if ph is None:         # kinematic pass: erased by YADE since the last sync
                continue
            ph.unp = u
            if check:       # every bond passed to relax is intact and has its entry from step()
                self._unp[(int(ij[k][0]), int(ij[k][1]))] = u
        self.writes += len(changed) + len(refreeze)
        from yade import Vector3
        zero = Vector3(0.0, 0.0, 0.0)   # (a Vector3 is written 5x faster than a tuple, docs/experiments/interaction_access_floor.py)
        for k in refreeze.tolist():
            ph = phys[k]
            if ph is None:
                continue
            ph.shearForce = zero
            ph.initCohesion = True     # YADE sets its adhesions anew at the next step
        if self._strengths:
            for k in refreeze.tolist():
                self._forget(*ij[k])
        return new, broken

    def flip(self, bonds, ij=None, unp=None, pen=None, alive=None):
        """Delaunay flips (2D, relax mode) of the intact ones of ``bonds``, planned by
        model.flip_plan on the current positions.  The new diagonal CD is bonded where it is
        (rest length = current distance: no force) with an intact bond's strengths: a touching
        pair is refrozen as touching pairs are, a separated one is bonded through YADE's
        ``createInteraction`` with the cohesive fields set by hand (``initCohesion`` alone leaves
        a separated pair without adhesion).  The old diagonal AB (spheres apart) is erased: a
        broken pair would keep its rest length, push as a contact between separated spheres and
        refreeze across CD.  The triangles' reference areas are shared out
        (model.split_reference).  ``ij``, ``unp``, ``pen``, ``alive``: the bonds' body ids, rest
        overlaps and overlaps [m] and which are intact, as the pass left them (read from YADE
        if None)."""
        from yade import utils
        O, n = self.O, self.n
        if alive is None:
            alive = np.array([not b.phys.cohesionBroken for b in bonds], bool)
        idx = np.nonzero(alive)[0]
        live = [bonds[k] for k in idx]
        if not live:
            return
        if self._tmpl is None:
            ph = live[0].phys
            self._tmpl = (ph.normalAdhesion, ph.shearAdhesion, ph.fragile, ph.unpMax)
        ij = np.array([(b.id1, b.id2) for b in live]) if ij is None else ij[idx]
        tri, _ = self._triangles(ij)
        if not len(tri):
            return
        pos = particle_positions(n)[:, [0, 2]]
        if unp is None:
            unp = np.array([b.phys.unp for b in bonds])
        if pen is None:
            pen = np.array([b.geom.penetrationDepth for b in bonds])
        L = self.rest_ref - unp[idx]                 # rest lengths
        touching = pen[idx] >= 0
        for k, A, B, C, D, lengths in model.flip_plan(ij, tri, pos, L, touching, self.flip_angle):
            i = O.interactions[C, D] if O.interactions.has(C, D) else None
            self._forget(C, D)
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
            ref = (self._tri_ref.pop(tuple(sorted((A, B, C))), self.area0)
                   + self._tri_ref.pop(tuple(sorted((A, B, D))), self.area0))
            self._tri_ref[tuple(sorted((A, C, D)))], self._tri_ref[tuple(sorted((B, C, D)))] = \
                model.split_reference(ref, *lengths[1:])
            self._tri_key = None                     # the reference areas changed: rebuild the cache
            O.interactions.erase(*ab)
            self._forget(*ab)
            self._unp.pop(ab, None)
            self.flipped += 1

    def _scan(self, loose):
        """The ice's intact bonds in O.interactions' order, as (interaction, id1, id2, phys); the
        touching unbonded ice pairs are appended to ``loose``."""
        n = self.n
        for i in self.O.interactions:
            if not i.isReal:
                continue
            id1, id2 = i.id1, i.id2
            if id1 >= n or id2 >= n:
                continue
            ph = i.phys
            if ph.cohesionBroken:
                loose.append(i)
                continue
            yield i, id1, id2, ph

    def _strength(self, id1, id2, ph):
        """(normalAdhesion, shearAdhesion, tan friction) of the intact bond id1-id2, read once per bond
        life (0.6 us a field) and cached until _forget."""
        st = self._strengths.get((id1, id2))
        if st is None:
            st = self._strengths[(id1, id2)] = (ph.normalAdhesion, ph.shearAdhesion, ph.tangensOfFrictionAngle)
        return st

    def _forget(self, a, b):
        """Drop the cached strengths of the bond between bodies a and b (either order)."""
        self._strengths.pop((int(a), int(b)), None)
        self._strengths.pop((int(b), int(a)), None)

    # -- checkpoint state --------------------------------------------------------
    def state(self):
        return {"rng": self.rng.bit_generator.state, "t_last": self.t_last, "melted": self.melted,
                "exchanged": self.exchanged, "fractured": self.fractured, "flipped": self.flipped,
                "tri_ref": [[*k, v] for k, v in self._tri_ref.items()],
                "unp": [[a, b, u] for (a, b), u in self._unp.items()],
                "refrozen": self.refrozen, "passes": self.passes, "loose": self.loose,
                "last_max_lam_dt": self.last_max_lam_dt, "max_lam_dt": self.max_lam_dt, "K": self.K,
                "period_changes": self.period_changes, "lam_w_avg": self.lam_w_avg,
                "creep_ratio": self.creep_ratio, "quasi_warned": self.quasi_warned,
                **({"t_sync": self._t_sync} if hasattr(self, "_t_sync") else {}),
                **({"since_sync": self._since_sync, "kin": {name: self._kin[name].tolist() for name in KIN_ARRAYS}}
                   if self._kin is not None else {})}

    def set_state(self, s):
        self.rng.bit_generator.state = s["rng"]
        self.t_last, self.melted, self.refrozen, self.passes = s["t_last"], s["melted"], s["refrozen"], s["passes"]
        self.loose, self.last_max_lam_dt, self.max_lam_dt = s["loose"], s["last_max_lam_dt"], s["max_lam_dt"]
        self.exchanged = s.get("exchanged", 0)
        self.fractured = s.get("fractured", 0)
        self.flipped = s.get("flipped", 0)
        self.K = s.get("K", self.K)
        self.period_changes = s.get("period_changes", 0)
        self.lam_w_avg = s.get("lam_w_avg", 0.0)
        self.creep_ratio = s.get("creep_ratio", CREEP_RATIO_CAP)
        self.quasi_warned = s.get("quasi_warned", False)
        if "t_sync" in s:               # kinematic: refreezing resumes over the time since the last sync
            self._t_sync = s["t_sync"]
        if "kin" in s:                  # kinematic: the owned arrays, their YADE objects found again
            k = {name: np.array(v, dtype=np.int64 if name in ("ij", "refresh", "made") else float)
                 for name, v in s["kin"].items()}
            k["ij"] = k["ij"].reshape(-1, 2)
            k["bonds"] = _objects([self.O.interactions[int(a), int(b)] for a, b in k["ij"].tolist()])
            k["phys"] = _objects([i.phys for i in k["bonds"]])
            self._kin, self._since_sync = k, s["since_sync"]
        self._tri_ref = {(int(p), int(q), int(r)): float(v) for p, q, r, v in s.get("tri_ref", [])}
        self._tri_key = None
        self._unp = {(int(a), int(b)): float(u) for a, b, u in s.get("unp", [])}

    def measure(self):
        return {"melted": self.melted, "refrozen": self.refrozen, "loose": self.loose, "exchanged": self.exchanged,
                "flipped": self.flipped,
                "fractured": self.fractured,
                "lambda_dt_max": self.last_max_lam_dt, "creep_time_ratio": self.creep_ratio,
                **({"melt_period": self.K, "lambda_w_dt": self.last_lam_w_dt} if self.lambda_dt > 0 else {})}

    def report(self):
        return {"A_requested": self.A, "A_raw": self.A_raw, "lattice_constant_c": self.c,
                "bond_volume_m3": self.V, "K": self.K, "K_max": self.K_max, "melt_lambda_dt": self.lambda_dt,
                "period_changes": self.period_changes, "refreeze_rate": self.refreeze_rate,
                "relax_volume": self.volume, "relax_break_stretch": self.break_stretch,
                "relax_flip": self.flip_angle, "flipped": self.flipped,
                "creep_fracture": self.fracture, "fractured": self.fractured, "melted": self.melted,
                "passes": self.passes, "wall_per_pass_s": self.wall / max(1, self.passes),
                "max_lambda_dt": self.max_lam_dt, "melt_energy": self.energy, "elastic_time_s": self.t_elastic,
                "creep_read": self.read, "creep_sync": self.sync_every, "syncs": self.syncs, "refreeze_scans": self.refreeze_scans,
                "sync_wall_s": self.sync_wall, "relax_writes": self.writes, "erased_by_yade": self.erased}


REFREEZE_DT_MAX = 0.02   # kinematic: refreezing (a sync, or a scan of the loose pairs alone) at least when lambda_f
#                          times the time since the last one reaches this, so it is not delayed (tests/test_creep.py)
KIN_ARRAYS = ("ij", "made", "unp", "r1", "r2", "nadh", "sadh", "tanf", "us_ref", "phi_ref", "th1_ref", "th2_ref", "beta_ref", "refresh")   # the kinematic pass's owned arrays, saved with checkpoints


def _objects(seq):
    """A numpy array of Python objects (the kinematic pass's YADE interactions and their physics),
    so that removing bonds is one gather rather than a list rebuilt in Python."""
    out = np.empty(len(seq), dtype=object)
    out[:] = list(seq)
    return out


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


def read_mode(vals):
    """The creep pass's reading (``creep_read``) with ``auto`` resolved: kinematic in 2D with
    creep_fracture=pass, where it is implemented; yade otherwise."""
    read = vals.get("creep_read", "auto")
    if read == "auto":
        ok = vals["dim"] == 2 and vals.get("creep_fracture", "pass") == "pass"
        read = "kinematic" if ok else "yade"
    return read


def engine(sim):
    """The creep engine of the scene's creep parameters: a PyRunner every ``melt_period`` steps,
    placed after the integrator (the options were checked by engines/run/checks.py before the
    run started)."""
    v = sim.vals
    A, fracture = v["A"], v.get("creep_fracture", "pass")
    if fracture == "pass":
        make_ductile(sim.O, sim.setup.packing.n)
    c = Creep.from_sim(sim, A=A, K=v["melt_period"], refreeze_rate=v["refreeze_rate"], melt=v["melt"],
                       mode=v["creep_mode"], seed=v["seed"], melt_mode=v["melt_mode"],
                       volume=v.get("relax_volume", "linear"), break_stretch=v.get("relax_break_stretch", 0.0),
                       fracture=fracture, flip=v.get("relax_flip", 0.0), lambda_dt=v.get("melt_lambda_dt", 0.0),
                       energy=v.get("melt_energy", "full"), read=read_mode(v),
                       sync=v.get("creep_sync", 50))
    runner = sim.py_engine(c)
    sim.runner.open_work = True     # rest lengths change: the guard's energy accounting is open
    sim.runner.bonds_change = True  # pairs refreeze and rest offsets move: records rescan the interactions
    scale = A / v["A_phys"]
    sim.runner.measures.append(lambda: {**c.measure(), "t_phys": sim.O.time * scale})
    sim.runner.info["creep"] = c.report()
    sim.runner.info["time_scale_A_sim_over_A_phys"] = scale
    return runner
