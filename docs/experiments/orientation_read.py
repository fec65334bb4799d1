"""Two ways to read 2D particles' rotation angles about y from YADE 2023.02a, timed and compared bit for bit.

    yade -n -x docs/experiments/orientation_read.py

engines/yade/block.particle_angles_2d reads each body's quaternion (``state.ori``, then its y and w components)
and takes 2 atan2(q_y, q_w) in numpy.  ``state.rot()`` returns the rotation vector from the reference
orientation (the identity, which no scene changes), whose y component is the same angle for |theta| < pi and
the angle wrapped into [-pi, pi] beyond it.  Prints the time of each read for 2,040 bodies (the 60 m calving
block) and, over 45,000 angles (uniform in +-3.1 rad, and small ones, each after three products with small
y-rotations as the integrator makes them), how many agree bit for bit and the largest difference.
"""
import time

import numpy as np
from yade import O, utils
from yade.minieigenHP import Quaternion, Vector3


def angles_quaternion(states):
    ori = [st.ori for st in states]
    return 2.0 * np.arctan2(np.array([o[1] for o in ori]), np.array([o[3] for o in ori]))


def angles_rot(states):
    return np.array([st.rot()[1] for st in states])


def bodies(angles, rng):
    O.reset()
    states = []
    for k, a in enumerate(angles):
        b = utils.sphere((k, 0, 0), 0.5)
        q = Quaternion(Vector3(0, 1, 0), float(a))
        for _ in range(3):
            q = Quaternion(Vector3(0, 1, 0), float(rng.normal(0, 1e-4))) * q
        b.state.ori = q
        O.bodies.append(b)
        states.append(b.state)
    return states


def per_call_ms(f, states, n=50):
    t0 = time.perf_counter()
    for _ in range(n):
        f(states)
    return (time.perf_counter() - t0) / n * 1e3


rng = np.random.default_rng(1)
st = bodies(rng.uniform(-3.1, 3.1, 2040), rng)
print(f"2,040 bodies: quaternion read {per_call_ms(angles_quaternion, st):.2f} ms, rot() read "
      f"{per_call_ms(angles_rot, st):.2f} ms")
ang = np.concatenate([rng.uniform(-3.1, 3.1, 20000), rng.normal(0, 1e-3, 20000), rng.normal(0, 1e-6, 5000)])
st = bodies(ang, rng)
d = angles_rot(st) - angles_quaternion(st)
print(f"{len(d)} angles: {int(np.sum(d == 0))} equal bit for bit, largest difference {np.abs(d).max():.3g} rad")
st = bodies([3.5, -3.5], rng)
print("beyond pi (3.5, -3.5 rad): quaternion", angles_quaternion(st), "rot()", angles_rot(st))
