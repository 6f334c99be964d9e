"""The kernels' numba cache folders: one per digest of the sources a kernel reaches, old ones pruned."""
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numba
import pytest

from pipeline import _numba_cache, _sources

REPO = Path(__file__).resolve().parents[1]


def _folders(root, n):
    paths = []
    for i in range(n):
        path = root / f"numba-0.0-{i:016x}"
        path.mkdir(parents=True)
        (path / "kernel.nbi").write_bytes(b"x")
        os.utime(path, (1_000_000 + i, 1_000_000 + i))  # folder i last used at t = 1e6 + i s
        paths.append(path)
    return paths


def test_prune_keeps_the_most_recently_used(tmp_path):
    paths = _folders(tmp_path, 12)
    (tmp_path / "notes").mkdir()  # not a cache folder: never touched
    removed = _numba_cache.prune(tmp_path, keep=3)
    assert sorted(removed) == sorted(paths[:9])
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([p.name for p in paths[9:]] + ["notes"])
    assert (paths[11] / "kernel.nbi").exists()


def test_prune_within_the_limit_removes_nothing(tmp_path):
    paths = _folders(tmp_path, 4)
    assert _numba_cache.prune(tmp_path, keep=4) == [] and _numba_cache.prune(tmp_path / "absent") == []
    assert all(p.exists() for p in paths)


def test_the_root_is_under_the_user_cache_unless_numba_cache_dir_is_set(monkeypatch, tmp_path):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert _numba_cache.cache_root() == tmp_path / "xdg" / "euler-disk"
    path = _numba_cache.folder("ab" * 20)
    assert path.parent == tmp_path / "xdg" / "euler-disk" and path.name == f"numba-{numba.__version__}-{'ab' * 8}"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))  # wins
    assert _numba_cache.cache_root() == tmp_path / "mine" / "euler-disk"


def test_a_kernel_is_keyed_by_its_closure_and_a_specialization_also_by_its_bindings():
    from pipeline.physics import kinematics
    from pipeline.simulation import integrate_disk

    frame = _numba_cache.kernel_sources(kinematics.frame.py_func)  # its module's imports add nothing
    assert _sources.package_closure(*frame) == _sources.package_closure("pipeline.physics.kinematics")
    loop = set(_numba_cache.kernel_sources(integrate_disk.py_func))
    assert {"pipeline.integrate.rk", "pipeline.physics.dynamics"} <= loop
    folder = Path(integrate_disk._cache.cache_path).parent
    assert folder.name.endswith(_sources.closure_digest(*sorted(loop))[:16])


# Compiles kinematics.frame (about a second) in a fresh process with the cache in ``XDG_CACHE_HOME``
# and prints whether it was loaded and the cache folders.
PROBE = """\
import json
from pipeline.physics import kinematics
kinematics.frame(0.1, 0.2, 0.3)
print(json.dumps({"hits": sum(kinematics.frame.stats.cache_hits.values()), "folder": kinematics.frame._cache.cache_path}))
"""


@pytest.fixture
def package_copy(tmp_path):
    shutil.copytree(REPO / "pipeline", tmp_path / "src" / "pipeline", ignore=shutil.ignore_patterns("__pycache__"))
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "src"), "XDG_CACHE_HOME": str(tmp_path / "cache")}
    env.pop("NUMBA_CACHE_DIR", None)
    return tmp_path / "src" / "pipeline", env


def _probe(env):
    # Run from the copy's folder: with ``-c`` the working directory comes first on sys.path.
    done = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, env=env, timeout=300,
                          cwd=env["PYTHONPATH"])
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_an_edit_the_kernel_reaches_recompiles_it_and_another_edit_does_not(package_copy):
    package, env = package_copy
    first = _probe(env)
    assert first["hits"] == 0 and Path(first["folder"]).is_relative_to(Path(env["XDG_CACHE_HOME"]) / "euler-disk")
    assert _probe(env) == {**first, "hits": 1}  # loaded
    with open(package / "report" / "html.py", "a") as f:  # not reached from the kernels
        f.write("# edited\n")
    assert _probe(env) == {**first, "hits": 1}
    with open(package / "physics" / "parameters.py", "a") as f:  # reached: physics/__init__ imports it
        f.write("# edited\n")
    edited = _probe(env)
    assert edited["hits"] == 0 and Path(edited["folder"]).parent != Path(first["folder"]).parent  # never stale


def test_the_command_line_prunes_old_folders(package_copy, tmp_path):
    _, env = package_copy
    root = Path(env["XDG_CACHE_HOME"]) / "euler-disk"
    paths = _folders(root, _numba_cache.KEEP_FOLDERS + 3)
    done = subprocess.run([sys.executable, "-m", "pipeline", "compare", str(tmp_path / "a"), str(tmp_path / "b")],
                          capture_output=True, text=True, env=env, timeout=300, cwd=env["PYTHONPATH"])
    assert done.returncode == 2, done.stderr  # no such runs, after pruning
    assert sorted(p.name for p in root.iterdir()) == sorted(p.name for p in paths[3:])
