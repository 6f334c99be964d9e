"""The package's numba cache folders: one per source version, the stale ones pruned."""
import os

from pipeline import _numba_cache


def _folders(root, n):
    paths = []
    for i in range(n):
        path = root / f"numba-0.0-{i:016x}"
        path.mkdir()
        (path / "kernel.nbi").write_bytes(b"x")
        os.utime(path, (1_000_000 + i, 1_000_000 + i))  # folder i last used at t = 1e6 + i s
        paths.append(path)
    return paths


def test_prune_keeps_the_current_and_the_most_recently_used(tmp_path):
    paths = _folders(tmp_path, 12)
    (tmp_path / "notes").mkdir()  # not a cache folder: never touched
    current = paths[0]  # the oldest by modification time, but in use
    removed = _numba_cache.prune(current, keep=3)
    assert sorted(removed) == sorted(paths[1:9])
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([p.name for p in [current, *paths[9:]]] + ["notes"])
    assert (current / "kernel.nbi").exists()
    assert current.stat().st_mtime > paths[11].stat().st_mtime  # marked as just used


def test_prune_of_a_fresh_folder_removes_nothing_within_the_limit(tmp_path):
    paths = _folders(tmp_path, 4)
    assert _numba_cache.prune(tmp_path / "numba-0.0-new", keep=4) == []
    assert all(p.exists() for p in paths)


def test_package_folder_is_keyed_by_the_source(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    path = _numba_cache.folder()
    assert path.parent == tmp_path / "euler-disk" and path.name.startswith("numba-")
    assert _numba_cache.folder() == path
