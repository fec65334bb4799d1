"""engines/model/portable.py: expm1 and arctan2 made of correctly rounded operations only, so that creep runs do
not depend on the CPU's numpy kernels.  Checked against Python's math (libm, an independent implementation) and,
in subprocesses with numpy's AVX-512, AVX2 and FMA3 kernels switched off, byte for byte against themselves."""
import math
import os
import subprocess

import numpy as np

from conftest import PY, ROOT
from engines.model import portable

NO_AVX512 = "AVX512F,AVX512CD,AVX512_SKX,AVX512_CLX,AVX512_CNL,AVX512_ICL"
SCRIPT = """
import hashlib, sys
import numpy as np
sys.path.insert(0, {root!r})
from engines.model import portable
rng = np.random.default_rng(3)
x = np.concatenate([-rng.random(20000) * 50, -rng.random(20000) * 1e-3, rng.random(2000) * 5])
y, z = rng.standard_normal(20000), rng.standard_normal(20000) * 1e3
h = lambda a: hashlib.md5(np.ascontiguousarray(a).tobytes()).hexdigest()
print(h(portable.expm1(x)), h(portable.arctan2(y, z)), h(np.expm1(x)), h(np.arctan2(y, z)))
"""


def test_expm1_matches_libm():
    rng = np.random.default_rng(1)
    x = np.concatenate([-rng.random(5000) * 60, -rng.random(5000) * 1e-4, rng.random(1000) * 5,
                        [0.0, -1e-300, -40.0, -41.0, -745.0]])
    ref = np.array([math.expm1(v) for v in x])
    got = portable.expm1(x)
    ulps = np.abs(got - ref) / np.spacing(np.abs(ref))
    neg = x <= 0        # the creep maths: x = -lambda dt; positive x double their error at each doubling
    assert ulps[neg].max() <= 4 and ulps.max() <= 16, (ulps[neg].max(), ulps.max())


def test_arctan2_matches_libm():
    rng = np.random.default_rng(2)
    y = np.concatenate([rng.standard_normal(5000) * np.exp(rng.uniform(-12, 12, 5000)), [0, 0, 1, -1, 1, -1, 3]])
    x = np.concatenate([rng.standard_normal(5000) * np.exp(rng.uniform(-12, 12, 5000)), [0, -1, 0, 0, -1, -1, 3]])
    ref = np.array([math.atan2(a, b) for a, b in zip(y, x)])
    got = portable.arctan2(y, x)
    assert np.all(np.abs(got - ref) <= 4 * np.spacing(np.abs(ref)) + 1e-300), \
        np.max(np.abs(got - ref) / np.spacing(np.abs(ref)))


def test_same_bytes_under_every_numpy_kernel():
    outs = []
    for off in ("", NO_AVX512, NO_AVX512 + ",AVX2,FMA3"):
        env = dict(os.environ, NPY_DISABLE_CPU_FEATURES=off) if off else dict(os.environ)
        p = subprocess.run([PY, "-c", SCRIPT.format(root=ROOT)], env=env, capture_output=True, text=True, timeout=60)
        assert p.returncode == 0, p.stderr
        outs.append(p.stdout.split())
    assert outs[0][:2] == outs[1][:2] == outs[2][:2]
    # numpy's own functions are the reason: on a CPU with AVX-512, np.expm1 and np.arctan2 change with the kernels
    with open("/proc/cpuinfo") as f:
        if "avx512f" in f.read():
            assert outs[0][2:] != outs[1][2:]
