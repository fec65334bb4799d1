"""HiDEM's bond-failure rule (pure numpy): a bond breaks when its stretch plus a bending term exceeds its
strength, with no shear term, and compression (a negative stretch) protects it.

joeatodd/HiDEM, src/wave2.f90 (its fracture check, every time step): LOAD = (DL - L) + 0.05 MAXV, DL and L the
bond's current and initial length and MAXV the largest absolute difference of the two particles' rotation
angles; the bond breaks when LOAD > MLOAD once t > fractime.  HiDEM's lengths are metres and its strength
is MLOAD = 2e-4 x SCL (src/wave2.f90, SCL its particle size), a strain times a; so the 0.05 is a bending arm of
0.05 m (0.05 a at HiDEM's usual SCL = 1 m).  engines/yade/bending_fracture.py applies it in YADE.
"""
import numpy as np


def bond_load(dist, rest, dtheta, arm):
    """HiDEM's bond load [m]: stretch (dist - rest, compression negative) plus ``arm`` [m] times the bond's
    bending angle |dtheta| [rad].  Arrays of one value per bond."""
    return (np.asarray(dist, dtype=float) - rest) + arm * np.abs(dtheta)


def breaking(load, strength):
    """Which bonds break: load above strength (both lengths [m], one per bond)."""
    return np.asarray(load) > strength
