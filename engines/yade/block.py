"""The bonded-particle ice model in YADE: materials, block, floors, engines, bonding.

Elastic-brittle ice (paper Sect. 2): spheres joined by YADE ``CohFrictMat`` bonds
with normal, shear, bending and twisting stiffness (``Law2_ScGeom6D_CohFrictPhys_
CohesionMoment``, total-form moments).  A bond breaks for good (``fragile``) when
its normal force reaches ``kn eps_c a`` (tensile bond strain eps_c) or its shear
force reaches ``shear_strength_ratio`` times that; moments never break a bond in
this YADE version (its bond physics has no moment strength: tests/test_bond_bending.py),
so bending failure shows up through the normal forces of the stretched side (calving.py's
``fracture_rule=hidem`` breaks bonds by HiDEM's stretch-plus-bending rule instead:
engines/yade/bending_fracture.py).  Broken
contacts that touch are frictional (Coulomb, ``friction``).  No mass is lost when bonds break.

Inelastic collisions: YADE's CohFrict law has no contact dashpot, so the paper's
C' (N s/m) is mapped onto NewtonIntegrator's local (Cundall) damping with the same
restitution for a two-particle collision (material.local_damping_from_contact_damping);
``dampGravity=False`` so free fall and buoyancy are not damped.

Floors are fixed boxes below the block: ``rigid`` (frictional, ~2x the bond
stiffness), ``frictionless`` (rigid, no friction) and ``soft`` (linear normal and
tangential springs floor_kn, floor_ks per particle contact, Coulomb-limited by
floor_friction: the paper's "muddy sea floor").
"""
import itertools
import math
import operator

import numpy as np

from ..model import material
from ..model.creep import body_angles_2d
from ..model.ice import (RIGID_FLOOR_FACTOR, cryostatic_bond_force, cryostatic_pressure, floor_springs, gravity_vector,
                         porosity_mask, weibull_factors)

ICE_LABEL = "ice"
FLOOR_LABEL = "floor"


def build(O, packing, micro, vals, damping):
    """Populate an empty Omega with the block, its floor and the block's engines.

    Returns a dict with the ice body ids, masses, radii and the engine handles.
    Bodies 0..N-1 are the particles (in packing order); the floor comes after.
    """
    from yade import utils
    from yade.wrapper import (CohFrictMat, ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb,
                              Bo1_Box_Aabb, InteractionLoop, Ig2_Sphere_Sphere_ScGeom6D,
                              Ig2_Box_Sphere_ScGeom6D, Ip2_CohFrictMat_CohFrictMat_CohFrictPhys,
                              Law2_ScGeom6D_CohFrictPhys_CohesionMoment, NewtonIntegrator, MatchMaker)
    ice = CohFrictMat(young=micro.young, poisson=micro.poisson, density=micro.density,
                      frictionAngle=math.atan(vals["friction"]), isCohesive=True, fragile=True,
                      momentRotationLaw=True, normalCohesion=micro.normal_cohesion,
                      shearCohesion=micro.shear_cohesion, alphaKr=vals["alpha_kr"],
                      alphaKtw=vals["alpha_kr"], etaRoll=-1.0, etaTwist=-1.0, label=ICE_LABEL)
    ice_id = O.materials.append(ice)
    R = micro.radius
    block = [utils.sphere(tuple(x), R, material=ice) for x in packing.pos]
    ids = O.bodies.append(block)
    if packing.dim == 2:
        for b in block:
            b.state.blockedDOFs = "yXZ"
    matches = [(ice_id, ice_id, math.atan(vals["friction"]))]
    floor_id = None
    kind = vals["floor"]
    if kind != "none":
        kn, ks = floor_springs(vals, micro)
        if kind == "soft":
            Ef = material.floor_young(kn, micro.young, R)
            nuf = material.floor_poisson(ks, Ef, micro.young, micro.poisson, R)
        else:
            Ef, nuf = RIGID_FLOOR_FACTOR * micro.young, micro.poisson
        fric = 0.0 if kind == "frictionless" else vals["floor_friction"]
        fm = CohFrictMat(young=Ef, poisson=nuf, density=1000.0, frictionAngle=math.atan(fric),
                         isCohesive=False, momentRotationLaw=False, label=FLOOR_LABEL)
        fm_id = O.materials.append(fm)
        matches.append((ice_id, fm_id, math.atan(fric)))
        lo, hi = packing.pos.min(0), packing.pos.max(0)
        span = hi - lo + packing.a
        centre = 0.5 * (lo + hi)
        half_x = max(10.0 * span[0], 100.0 * packing.a)
        half_y = packing.a if packing.dim == 2 else max(10.0 * span[1], 100.0 * packing.a)
        thick = max(packing.a, 1.0)
        ztop = lo[2] - packing.a / 2.0
        floor_id = O.bodies.append(utils.box((centre[0], centre[1], ztop - thick), (half_x, half_y, thick),
                                             fixed=True, material=fm))
    ip2 = Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=True, setCohesionOnNewContacts=False,
                                                   frictAngle=MatchMaker(matches=matches, algo="min"),
                                                   label="ip2")
    law = Law2_ScGeom6D_CohFrictPhys_CohesionMoment(label="law")
    newton = NewtonIntegrator(damping=damping, dampGravity=vals["damp_gravity"],
                              gravity=tuple(gravity_vector(vals["g"], vals["tilt"])), label="newton")
    # the block's engines; bond() runs them for its zero-length step, and the scene's
    # engine list (engines/run/scene.py) places them with its own
    resetter = ForceResetter()
    collider = InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()], label="collider")
    iloop = InteractionLoop([Ig2_Sphere_Sphere_ScGeom6D(), Ig2_Box_Sphere_ScGeom6D()], [ip2], [law], label="iloop")
    O.engines = [resetter, collider, iloop, newton]
    masses = np.array([b.state.mass for b in block])
    return {"ids": np.array(ids), "mass": masses, "radius": np.full(len(ids), R), "law": law,
            "newton": newton, "ip2": ip2, "floor_id": floor_id, "resetter": resetter, "collider": collider,
            "iloop": iloop}


def bond(O, scene, packing, porosity=0.0, seed=0, weibull=0.0, cut=()):
    """Freeze the block: one step of zero length creates a bond on every touching
    pair, then every bond is put at rest (``unp`` = current overlap) and new
    contacts stop bonding.  (The integrator stays on for that step: switching it
    off with ``dead`` leaves the bonding step's forces in YADE's force container
    for the next step -- measured on 2023.02a.)  A fraction ``porosity`` of the bonds
    is then broken at random (seeded), and the (i, j) pairs in ``cut`` (a pre-cut crack)
    are broken too.  Returns the number of intact bonds."""
    ip2 = scene["ip2"]
    dt = O.dt
    O.dt = 0.0
    O.step()
    ip2.setCohesionNow = False
    n = len(scene["ids"])
    pairs = []
    for i in O.interactions:
        if i.isReal and i.id1 < n and i.id2 < n:
            i.phys.unp = i.geom.penetrationDepth
            i.phys.normalForce = (0.0, 0.0, 0.0)   # the zero-length step's force, now undone
            pairs.append((min(i.id1, i.id2), max(i.id1, i.id2)))
    O.dt = dt
    expected = {tuple(p) for p in packing.bonds.tolist()}
    got = set(pairs)
    if got != expected:
        raise RuntimeError(f"YADE bonded {len(got)} pairs, the packing has {len(expected)}")
    order = sorted(pairs)
    if weibull > 0:
        # bond strengths drawn from a Weibull distribution of modulus m scaled to
        # mean 1 (stream seeded apart from the porosity one so each knob alone
        # keeps the other's draws)
        w = weibull_factors(len(order), weibull, seed)
        for (a, b), f in zip(order, w):
            ph = O.interactions[a, b].phys
            ph.normalAdhesion *= float(f)
            ph.shearAdhesion *= float(f)
    kill = porosity_mask(len(order), porosity, seed)
    cut = {(min(int(a), int(b)), max(int(a), int(b))) for a, b in cut}
    if not cut <= got:
        raise RuntimeError(f"{len(cut - got)} of the pairs to cut are not bonded")
    kill |= np.array([p in cut for p in order], bool)
    for (a, b), k in zip(order, kill):
        if k:
            break_bond(O.interactions[a, b])
    return int((~kill).sum())


def particle_positions(n):
    """Positions [m] of the particles, bodies 0..n-1, as an (n, 3) array, read in bulk:
    ``coordsAndDisplacements`` covers every body with a shape in id order, and the
    particles come first by construction."""
    import yade._utils as yu
    return np.column_stack([np.asarray(yu.coordsAndDisplacements(ax)[0]) for ax in range(3)])[:n]


def vector_rows(F):
    """The rows of an (n, 3) array as tuples of Python floats, to hand to ``O.forces.addF`` / ``setPermF`` one
    body at a time: zipped from one list per axis, because Debian's numpy builds the nested list of
    ``F.tolist()`` slowly (585-625 us against 45 us for 1,836 rows); the values are the same bits."""
    return zip(*np.asarray(F, dtype=float).T.tolist())


_ORI, _QY_QW = operator.attrgetter("ori"), operator.itemgetter(1, 3)


def particle_angles_2d(states):
    """Rotation angles about y [rad] of 2D particles (they rotate about y only), from their ``State`` objects
    (cached by the caller: reading them is per body, YADE 2023.02a has no bulk accessor); each quaternion's
    y and w components are gathered by C-level getters into one flat array (no Python loop)."""
    q = np.fromiter(itertools.chain.from_iterable(map(_QY_QW, map(_ORI, states))), float, 2 * len(states))
    return body_angles_2d(q[0::2], q[1::2])


def intact_bonds(O, n):
    """The intact ice-ice bonds (bodies 0..n-1) now, as YADE's interactions, in its container's order."""
    return [i for i in O.interactions if i.isReal and i.id1 < n and i.id2 < n and not i.phys.cohesionBroken]


def interaction_rows(O):
    """(id1, id2, penetration depth less the rest offset unp [m], cohesionBroken) of every real interaction:
    the record's one Python pass over YADE's interactions (docs/experiments/record_aggregates.py times it)."""
    rows = []
    add = rows.append
    for i in O.interactions:
        if i.isReal:
            ph = i.phys
            add((i.id1, i.id2, i.geom.penetrationDepth - ph.unp, ph.cohesionBroken))
    return rows


class FollowedBonds:
    """The intact ice-ice bonds (bodies 0..n-1) at one moment, found by one pass over YADE's container and
    sorted by pair, then followed without rescanning it (runner.bond_scan).  ``offset`` is the largest
    rest offset |unp| [m] of any real interaction at that moment.

    How a followed bond is known to be intact, on YADE 2023.02a (tests/bond_states.py): an interaction that
    breaks in tension is reset (no phys, ``iterMadeReal`` -1) and one that a later touch makes real again
    gets a new ``iterMadeReal`` and a new phys without cohesion, so a bond whose interaction kept the
    ``iterMadeReal`` it had still has the phys held here, which a shear break flags (``cohesionBroken``).
    Reading those two fields costs 0.4-0.9 us a bond (docs/experiments/record_aggregates.py), against about 2 us
    for the interaction's phys."""

    def __init__(self, O, n):
        objs, ij, offset = [], [], 0.0
        for i in O.interactions:
            if i.isReal:
                ph = i.phys
                u = abs(ph.unp)
                if u > offset:
                    offset = u
                if i.id1 < n and i.id2 < n and not ph.cohesionBroken:
                    objs.append(i)
                    ij.append((i.id1, i.id2))
        order = sorted(range(len(ij)), key=ij.__getitem__)     # by pair: the container's order is its history's
        self.objs = [objs[k] for k in order]
        self.phys = [i.phys for i in self.objs]
        self.born = np.array([i.iterMadeReal for i in self.objs], dtype=np.int64)
        self.ij = np.array([ij[k] for k in order], dtype=np.int64).reshape(-1, 2)
        self.offset = offset

    def intact(self):
        """Boolean array: which followed bonds are still intact."""
        m = len(self.objs)
        made = np.fromiter((i.iterMadeReal for i in self.objs), dtype=np.int64, count=m)
        broken = np.fromiter((p.cohesionBroken for p in self.phys), dtype=bool, count=m)
        return (made == self.born) & ~broken

    def update(self):
        """Forget the bonds that broke (``ij`` stays the same array while none does: runner.fragments)."""
        ok = self.intact()
        if ok.all():
            return
        self.objs = [o for o, k in zip(self.objs, ok) if k]
        self.phys = [p for p, k in zip(self.phys, ok) if k]
        self.born, self.ij = self.born[ok], self.ij[ok]


def wall_overlap(O, walls, radius):
    """Largest (penetration depth - unp) / particle radius [-] over the real interactions of the bodies
    ``walls`` (floor boxes) with the particles (radius indexed by body id), 0 without any."""
    worst = 0.0
    n = len(radius)
    for w in walls:
        for i in O.interactions.withBody(w):
            if i.isReal:
                k = i.id2 if i.id1 == w else i.id1
                if k < n:
                    r = (i.geom.penetrationDepth - i.phys.unp) / radius[k]
                    if r > worst:
                        worst = r
    return worst


def break_bond(i):
    """Break a bond from Python into the state the law leaves after a failure (nothing to do for an
    interaction that YADE has erased)."""
    if i.phys is None:
        return
    i.phys.cohesionBroken = True
    i.phys.normalAdhesion = 0.0
    i.phys.shearAdhesion = 0.0


def prestress(O, scene, packing, rho, g, level=None, rho_w=0.0):
    """Put every intact bond at the cryostatic compression of its depth (``unp``
    shifted so the bond's normal force is the cryostatic bond force).  Interior
    particles then start in equilibrium under gravity (and buoyancy); free faces
    do not, which is the instability a terminus has once the ice or water that
    held its face is gone.  Returns the largest bond force [N]."""
    n = len(scene["ids"])
    zs = packing.pos[:, 2]
    layers = np.unique(np.round(zs / (0.01 * packing.a))) * 0.01 * packing.a
    radius = float(np.median(scene["radius"]))
    vol = float(np.median(scene["mass"])) / rho
    bonds = intact_bonds(O, n)
    if not bonds:
        return 0.0
    ij = np.array([(i.id1, i.id2) for i in bonds])
    zm = 0.5 * (zs[ij[:, 0]] + zs[ij[:, 1]])        # bodies 0..n-1 sit at the packing's positions
    f = cryostatic_bond_force(cryostatic_pressure(zm, layers, rho, g, level, rho_w, radius), vol, packing.a,
                              packing.dim)
    for i, fk in zip(bonds, f.tolist()):
        i.phys.unp = i.geom.penetrationDepth - fk / i.phys.kn
    fmax = float(f.max())
    return fmax
