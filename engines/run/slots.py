"""CPU slots shared by every run on this machine, so that ``make -j2 figures`` keeps both cores
busy without ever running more simulations than cores.

A run takes a slot after its checks pass and before it builds anything, and holds it until its
process exits (the operating system drops the lock however the process ends: a killed run frees its
slot).  Slots are ``flock`` locks on the files ``slot0 .. slot(N-1)`` of a folder; N comes from the
environment:

* ``GLACIER_SLOTS=N`` (unset or 0: no slots, every run starts at once, as before);
* ``GLACIER_SLOTS_DIR``: the folder of the lock files (default ``build/slots`` in the checkout);
* ``GLACIER_SLOTS_ALL=1``: this run takes every slot, so that it runs alone (the K study, whose
  wall times are its result).

``make figures`` sets ``GLACIER_SLOTS`` to the number of cores and runs its sweeps two at a time
(``make -j``); a batch of ``jobs=2`` inside it then waits for slots rather than oversubscribing.
"""
import fcntl
import os
import time

from .params import ParamError

ENV, ENV_DIR, ENV_ALL = "GLACIER_SLOTS", "GLACIER_SLOTS_DIR", "GLACIER_SLOTS_ALL"
POLL_S = 0.2

_held = []     # the open lock files of this process: closing them (at exit) frees the slots


def count():
    """The number of slots asked for by the environment (0: none); raises ParamError naming the
    variable when it is not a non-negative integer."""
    raw = os.environ.get(ENV, "").strip()
    if not raw:
        return 0
    try:
        n = int(raw)
    except ValueError:
        n = -1
    if n < 0:
        raise ParamError(ENV, f"{raw!r} is not a non-negative integer (the number of CPU slots, environment)")
    return n


def folder(root):
    return os.environ.get(ENV_DIR) or os.path.join(root, "build", "slots")


def _open(d, k):
    return open(os.path.join(d, f"slot{k}"), "a")


def hold(root, log=None):
    """Take a slot (all of them under ``GLACIER_SLOTS_ALL=1``), waiting as long as it takes; returns
    the seconds waited (0.0 when no slots are asked for).  ``log(msg)`` is told once when it waits."""
    n = count()
    if n == 0 or _held:
        return 0.0
    d = folder(root)
    os.makedirs(d, exist_ok=True)
    t0 = time.time()
    if os.environ.get(ENV_ALL, "") not in ("", "0"):
        if log:
            log(f"waiting for all {n} CPU slots ({ENV_ALL}=1)")
        for k in range(n):                       # in order: two such runs cannot deadlock
            f = _open(d, k)
            fcntl.flock(f, fcntl.LOCK_EX)
            _held.append(f)
        return time.time() - t0
    told = False
    while True:
        for k in range(n):
            f = _open(d, k)
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                f.close()
                continue
            _held.append(f)
            return time.time() - t0
        if log and not told:
            log(f"waiting for one of {n} CPU slots")
            told = True
        time.sleep(POLL_S)
