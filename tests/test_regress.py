"""The fast subset of the golden-value regression checks (make regress runs them all), under
three kernel settings: the native one, the Haswell/no-AVX-512 one (an AVX-512 machine run as an
AVX2 one) and Sandybridge/no-FMA/no-AVX2, which differs from the native kernels on every current
x86-64, so this one machine shows whether a golden value depends on the CPU's vector units."""
import subprocess

import pytest

from conftest import PY, ROOT


@pytest.mark.parametrize("kernel", ["native", "haswell", "sandybridge"])
def test_fast_regression_subset(kernel):
    p = subprocess.run([PY, "-m", "yade_scripts.studies.regress", "fast=1", f"kernel={kernel}"], cwd=ROOT,
                       capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "FAIL" not in p.stdout and " 0 failed" in p.stdout
    assert f"kernel={kernel}" in p.stdout


def test_timeseries_identical_across_kernels():
    """Stronger than the tolerances: every fast case's timeseries (energies, bonds, contacts,
    fragments, the scenes' own columns, to the last printed digit) is byte-identical under the
    three kernel settings.  Uses the runs the test above left in runs/regress/<kernel>/."""
    import json
    import os
    with open(os.path.join(ROOT, "data", "golden.json")) as f:
        names = [c["name"] for c in json.load(f)["cases"] if c.get("fast")]
    for kernel in ("native", "haswell", "sandybridge"):
        if not all(os.path.exists(os.path.join(ROOT, "runs", "regress", kernel, n, "manifest.json")) for n in names):
            test_fast_regression_subset(kernel)
    for n in names:
        ts = []
        for kernel in ("native", "haswell", "sandybridge"):
            with open(os.path.join(ROOT, "runs", "regress", kernel, n, "timeseries.csv"), "rb") as f:
                ts.append(f.read())
        assert ts[0] == ts[1] == ts[2], n


def test_kernel_settings_differ_here():
    """The sandybridge setting really changes the BLAS kernels on this machine (else the test above
    would prove nothing): the dense eigenvalue behind the stable dt differs in its last bits, or at
    least OpenBLAS reports another core."""
    from yade_scripts.studies import regress
    native, other = regress.kernel_report("native"), regress.kernel_report("sandybridge")
    assert native["openblas_core"] and other["openblas_core"] == "Sandybridge"
    assert native["openblas_core"] != other["openblas_core"] or native["numpy_simd"] != other["numpy_simd"]


def test_regress_refuses_bad_options_before_running():
    """Mistyped, out-of-range and inconsistent options: exit 2 with one line naming the option."""
    for words, name in ((["fsat=1"], "fsat"), (["kernel=avx"], "kernel"), (["runs=7", "spread=1"], "runs"),
                        (["spread=1", "kernel=haswell"], "spread"), (["fast=2"], "fast")):
        p = subprocess.run([PY, "-m", "yade_scripts.studies.regress", *words], cwd=ROOT, capture_output=True,
                           text=True, timeout=60)
        assert p.returncode == 2 and p.stderr.count("\n") == 1 and f"'{name}'" in p.stderr, (words, p.stderr)
        assert p.stdout == ""


def test_automatic_dt_drops_the_kernel_dependent_bits():
    """The two stable dts the AVX-512 and the AVX2 machine computed for the same 3D block (the
    issue's numbers) give one dt; rounding is downwards (never above the stable fraction) and keeps
    3 significant digits."""
    from engines.run.setup import round_down
    avx512, avx2 = 0.00021292449454543452, 0.00021292449454544347
    assert avx512 != avx2 and round_down(avx512) == round_down(avx2) == 0.000212
    for x in (1.0, 9.999e-5, 2.13e-4, 0.3 * 0.0007920789858021876):
        r = round_down(x)
        assert r <= x * (1 + 1e-12) and r > x * (1 - 1e-2) and float(f"{r:.3g}") == r
