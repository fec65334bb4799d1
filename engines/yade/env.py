"""Import YADE from Debian's /usr/bin/python3 or from inside the ``yade`` launcher.

Importing YADE into /usr/bin/python3 starts no network service (the ``yade``
launcher always opens a TCP prompt and an XML-RPC server); OpenMP threads are
fixed by OMP_NUM_THREADS *before* the import, so call :func:`load` once, early.
"""
import os
import sys

YADE_PY = "/usr/lib/x86_64-linux-gnu/yade-double/py"


def load(threads=1):
    if "yade" not in sys.modules:
        os.environ["OMP_NUM_THREADS"] = str(threads)
        if YADE_PY not in sys.path:
            sys.path.insert(0, YADE_PY)
        # YADE prints its banner on stdout at import: keep stdout for results
        fd = os.dup(1)
        os.dup2(2, 1)
        try:
            import yade  # noqa: F401
        finally:
            os.dup2(fd, 1)
            os.close(fd)
    import yade
    return yade


def version():
    import yade.config
    return yade.config.version


def under_launcher():
    """True when running inside ``yade`` / ``yade-batch`` rather than python3."""
    return os.path.basename(sys.executable).startswith("yade") or "yade" in os.path.basename(
        getattr(sys.modules.get("__main__"), "__file__", "") or "")
