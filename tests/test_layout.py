"""Imports run one way: scenes and studies -> engines.run -> engines.yade -> engines.model, and
neither engines.model nor analysis ever imports YADE (analysis may use engines.model and the
parameter parser, engines.run.params)."""
import glob
import os

import pytest

from engines.run import deps

ROOT = deps.ROOT


def files(pattern):
    return sorted(os.path.relpath(p, ROOT) for p in glob.glob(os.path.join(ROOT, pattern), recursive=True))


def imports_yade(path):
    return any(n == "yade" or n.startswith("yade.") for n in deps.imported(os.path.join(ROOT, path)))


@pytest.mark.parametrize("path", files("engines/model/*.py"))
def test_model_uses_only_model(path):
    used = deps.closure([os.path.join(ROOT, path)])
    assert not imports_yade(path)
    assert [u for u in used if not u.startswith("engines/model/") and u != "engines/__init__.py"] == []


@pytest.mark.parametrize("path", files("engines/yade/*.py"))
def test_yade_layer_never_imports_the_run_machinery(path):
    used = deps.closure([os.path.join(ROOT, path)])
    assert [u for u in used if u.startswith(("engines/run/", "analysis/", "yade_scripts/"))] == []


@pytest.mark.parametrize("path", files("analysis/**/*.py"))
def test_analysis_never_imports_yade(path):
    used = deps.closure([os.path.join(ROOT, path)])
    bad = [u for u in used if u.startswith(("engines/yade/", "yade_scripts/"))
           or (u.startswith("engines/run/") and u not in ("engines/run/__init__.py", "engines/run/params.py"))]
    assert bad == []
    assert not any(imports_yade(u) for u in used)


def test_the_check_sees_a_yade_import(tmp_path):
    """The checker itself: a module importing yade is seen (so the tests above can fail)."""
    p = tmp_path / "m.py"
    p.write_text("def f():\n    from yade import O\n")
    assert "yade" in deps.imported(str(p))
