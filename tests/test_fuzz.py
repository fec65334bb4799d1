"""Bad input never runs: every parameter of every scene, fuzzed with NaN, +-inf, 0, negative and huge
values, wrong types, empty values, lists with bad members and repeated keys.  Each bad case is refused
with the parameter named, before anything is written.  The loop runs over the scenes in yade_scripts/
and over each scene's own parameter table, so a new scene or parameter is fuzzed without editing this
file.  Which values are bad comes from each parameter's documented kind and range (an oracle written
here, not the parser's own check)."""
import glob
import json
import math
import os
import subprocess

import pytest

from conftest import PY, ROOT

from engines.run import params as P
from engines.run import scene as S
from engines.run.launch import load_scene

SCENES = sorted(os.path.splitext(os.path.basename(f))[0] for f in glob.glob(os.path.join(ROOT, "yade_scripts", "*.py"))
                if not os.path.basename(f).startswith("_"))
FUZZ = ["nan", "inf", "-inf", "1e9999", "1e300", "-1e300", "1000000000000000000", "0", "-1", "1.5", "abc", "",
        "[1, nan]", "[1, 'a']", "[1, -1e300]", "True", "None", "{}"]


def literal(raw):
    import ast
    try:
        return ast.literal_eval(raw)
    except (ValueError, SyntaxError):
        return raw


def in_range(p, x):
    if p.choices is not None:
        return x in p.choices
    if p.lo is not None and (x < p.lo or (p.lo_open and x == p.lo)):
        return False
    return not (p.hi is not None and (x > p.hi or (p.hi_open and x == p.hi)))


def is_number(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def acceptable(p, raw):
    """Whether the documented kind and range of parameter p admit the word ``raw``."""
    v = literal(raw)
    if p.kind is float:
        return is_number(v) and in_range(p, float(v))
    if p.kind is int:
        return isinstance(v, int) and not isinstance(v, bool) and in_range(p, v)
    if p.kind is bool:
        return (v in (0, 1) and not isinstance(v, float)) and in_range(p, bool(v))
    if p.kind is list:
        items = [v] if is_number(v) else v
        return isinstance(items, (list, tuple)) and all(is_number(x) and in_range(p, x) for x in items)
    s = str(v)
    return bool(s) and (p.choices is None or s in p.choices)


def cases():
    for name in SCENES:
        mod = load_scene(name)
        for key, p in mod.TABLE.items():
            for raw in FUZZ:
                if not acceptable(p, raw):
                    yield name, mod, key, [f"{key}={raw}"]
            yield name, mod, key, [f"{key}={p.default!r}", f"{key}={p.default!r}"]    # repeated key


def test_fuzz_every_parameter_of_every_scene(tmp_path):
    assert len(SCENES) >= 8
    n = 0
    for name, mod, key, words in cases():
        out = tmp_path / f"{name}_{n}"
        with pytest.raises(P.ParamError) as e:
            S.prepare(name, mod.TABLE, argv=[f"out={out}", *words], check=getattr(mod, "check", None))
        assert e.value.name == key, (name, words, str(e.value))
        assert not out.exists(), (name, words)
        n += 1
    assert n > 1000          # every scene x every parameter x the bad values


def test_every_numeric_parameter_has_a_finite_range():
    """Without both bounds a huge value (1e300) would pass the parser and reach the run."""
    for p in P.REGISTRY.values():
        if p.kind in (int, float, list) and p.choices is None:
            assert p.lo is not None and p.hi is not None and math.isfinite(p.lo) and math.isfinite(p.hi), p.name


@pytest.mark.parametrize("name", SCENES)
def test_refusal_from_the_command_line(tmp_path, name):
    """The same refusals end the process with one line and exit 2, and no manifest."""
    mod = load_scene(name)
    first = next(iter(k for k, p in mod.TABLE.items() if p.kind is float))
    for words, key in [([f"{first}=nan"], first), (["seed=1", "seed=2"], "seed"), (["snapshots=[0.1, 'x']"],
                                                                                   "snapshots")]:
        out = tmp_path / "run"
        p = subprocess.run([PY, os.path.join(ROOT, "yade_scripts", name + ".py"), f"out={out}", *words],
                           capture_output=True, text=True, env=dict(os.environ, CI="1"), timeout=120)
        lines = p.stderr.strip().splitlines()
        assert p.returncode == 2 and len(lines) == 1 and f"'{key}'" in lines[0], (words, p.stderr)
        assert not out.exists()


def test_huge_block_is_refused_by_the_memory_estimate(tmp_path):
    """The issue's Lx=1e9 (out of range now) and a block inside the range that would not fit:
    one line naming the block's parameters, exit 2, no output."""
    for words in (["Lx=1e9"], ["Lx=3e4", "Lz=3e4"], ["dim=3", "Lx=300", "Ly=300", "Lz=300"]):
        out = tmp_path / "run"
        p = subprocess.run([PY, os.path.join(ROOT, "yade_scripts", "block.py"), f"out={out}", *words],
                           capture_output=True, text=True, env=dict(os.environ, CI="1"), timeout=120)
        assert p.returncode == 2 and "'Lx'" in p.stderr, p.stderr
        assert not out.exists()
    msg = p.stderr
    assert "particles" in msg and "GiB" in msg and "Ly=300" in msg


def test_no_complete_manifest_after_refusal(tmp_path):
    """A refused restart leaves the run's own manifest as it was."""
    out = tmp_path / "run"
    ok = subprocess.run([PY, os.path.join(ROOT, "yade_scripts", "block.py"), f"out={out}", "Lx=4", "Lz=4",
                         "t_end=0.02"], capture_output=True, text=True, env=dict(os.environ, CI="1"), timeout=120)
    assert ok.returncode == 0, ok.stderr
    m0 = (out / "manifest.json").read_bytes()
    p = subprocess.run([PY, os.path.join(ROOT, "yade_scripts", "block.py"), f"out={out}", "Lx=4", "Lz=4",
                        "t_end=0.04", "restart=1", "rho=nan"], capture_output=True, text=True,
                       env=dict(os.environ, CI="1"), timeout=120)
    assert p.returncode == 2 and "'rho'" in p.stderr
    assert (out / "manifest.json").read_bytes() == m0
    assert json.loads(m0)["status"] == "complete"


def test_parameter_page_is_the_registry():
    """Every parameter row of docs/parameters.md is the registry's own description (params.describe), so a
    range changed in the code cannot leave the documentation stale; every parameter has exactly one row; and
    the page is what analysis/results_page.py generates (scene defaults included)."""
    import re
    from analysis import results_page
    regen = "regenerate: /usr/bin/python3 analysis/results_page.py params=docs/parameters.md runs=- out=- readme=-"
    rows = {ln.split("|")[1].strip().strip("`"): ln for ln in P.describe(P.REGISTRY).splitlines()[2:]}
    with open(os.path.join(ROOT, "docs", "parameters.md")) as f:
        text = f.read()
    found = {}
    for ln in text.splitlines():
        m = re.match(r"^\| `([A-Za-z_0-9]+)` \| ", ln)
        if m and m.group(1) in rows:
            assert m.group(1) not in found, f"{m.group(1)}: two rows; {regen}"
            found[m.group(1)] = ln
    assert set(found) == set(rows), f"missing: {sorted(set(rows) - set(found))}; {regen}"
    for name, ln in found.items():
        assert ln == rows[name], f"{name}: {regen}"
    assert text == results_page.parameters_page(), regen
