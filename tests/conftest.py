"""Shared helpers: run a scene as a user would (engines/run/launch.py: Debian's python3, one thread)."""
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from engines.run import launch  # noqa: E402

PY = launch.PY
Result = launch.Result


def run_scene(scene, out, *words, timeout=900, env=None):
    """launch.run_scene with the words as arguments and a 900 s limit (a run past it fails its test)."""
    return launch.run_scene(scene, out, words, timeout=timeout, env=env)


@pytest.fixture
def scene_runner(tmp_path):
    def run(scene, *words, sub="run", **kw):
        return run_scene(scene, tmp_path / sub, *words, **kw)
    return run
