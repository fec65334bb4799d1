"""Contacts softer than the bonds (``contact_stiffness`` < 1).

YADE's ``Ip2_CohFrictMat_CohFrictMat_CohFrictPhys`` gives a new contact the stiffnesses of its
two materials (kn = 2 E1 R1 E2 R2 / (E1 R1 + E2 R2), ks the same with E nu, kr and ktw from ks),
and an interaction keeps the stiffnesses it was made with.  The bonds are made at the bonding step
(engines/yade/block.py), so scaling the ice material's ``young`` afterwards changes only the
interactions made later: every contact between particles that were not bonded to each other, and
every contact after a broken bond has opened (the fragile law erases an interaction once its
overlap is gone, and the collider makes a new one at the next touch).  A bond that breaks while its
particles stay pressed together keeps the bond's stiffness: a closed crack carries compression as the
intact ice does.

Why: a bond stands for the ice between two particle centres, but two pieces that meet touch at
asperities, a Hertzian contact whose stiffness grows from zero with the overlap (HiDEM's contacts
push with a 1e9 delta^1.5: 3 % of its bond stiffness at 1 mm).  What a softer contact can and
cannot change is measured in tests/test_stiffness.py (a bonded bar hitting another) and
tests/test_impact.py (2D blocks): it softens the impact of a single particle, but a piece several
particles long still puts the wave's strain v / (2 c) into what it hits, so bonds break near
v = 2 c eps_c whatever the ratio.

The floor's material is recomputed for the softer ice so that a new ice-floor contact keeps the
floor's springs (``floor_kn``, ``floor_ks`` for the soft floor; the rigid floor keeps its modulus).
The materials are saved with the scene, so a restart keeps the change.

Cost: none per step (two material writes at build time).
"""
from ..model import material
from ..model.ice import floor_springs
from .block import FLOOR_LABEL, ICE_LABEL


def soften(O, micro, vals):
    """Scale the ice material's modulus by ``vals['contact_stiffness']`` and rewrite the floor's
    for the soft floor's springs.  Returns the ice's new ``young`` [Pa] (unchanged at 1)."""
    r = float(vals.get("contact_stiffness", 1.0))
    ice = next(m for m in O.materials if m.label == ICE_LABEL)
    if r == 1.0:
        return ice.young
    ice.young = micro.young * r
    if vals.get("floor", "none") == "soft":
        kn, ks = floor_springs(vals, micro)
        for m in O.materials:
            if m.label == FLOOR_LABEL:
                m.young = material.floor_young(kn, ice.young, micro.radius)
                m.poisson = material.floor_poisson(ks, m.young, ice.young, micro.poisson, micro.radius)
    return ice.young


def install(sim):
    """After bonding: soften the contacts (nothing to redo on a restart: the materials are saved)."""
    if sim.resumed:
        return
    y = soften(sim.O, sim.setup.micro, sim.vals)
    sim.runner.info["contact_young_Pa"] = y
