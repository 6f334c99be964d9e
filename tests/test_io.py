"""Atomic writes never replace what is not a file, and never write through a link; a folder has
one writer at a time."""
import os
import subprocess
import sys

import pytest

from pipeline.cli import main
from pipeline.io import LOCK_NAME, OutputError, folder_lock, read_json, write_json


@pytest.mark.parametrize("make, kind", [
    (lambda p: p.mkdir(), "a directory"),
    (lambda p: os.mkfifo(p), "a FIFO"),
], ids=["directory", "fifo"])
def test_a_target_that_is_not_a_file_is_refused_and_left_alone(tmp_path, make, kind):
    target = tmp_path / "out.json"
    make(target)
    with pytest.raises(OutputError, match=f"out.json: is {kind}, not a file; give the path of a file"):
        write_json(target, {"a": 1})
    assert not target.is_file() and target.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]  # no temporary file left


def test_a_device_is_never_replaced(tmp_path):
    with pytest.raises(OutputError, match="/dev/null: is a character device"):
        write_json("/dev/null", {"a": 1})
    assert os.path.exists("/dev/null") and not os.path.isfile("/dev/null")


def test_a_symbolic_link_is_replaced_not_written_through(tmp_path):
    kept = tmp_path / "elsewhere.json"
    write_json(kept, {"kept": True})
    link = tmp_path / "out.json"
    link.symlink_to(kept)
    write_json(link, {"new": True})
    assert not link.is_symlink() and read_json(link) == {"new": True}
    assert read_json(kept) == {"kept": True}


def test_compare_into_a_directory_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "taken").mkdir()
    for name in ("a", "b"):
        (tmp_path / name).mkdir()
    code = main(["compare", "a", "b", "-o", "taken"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "taken" in err[0], err


def test_a_full_disk_keeps_the_previous_outputs_and_is_one_line(tmp_path, capsys, monkeypatch):
    import errno

    import numpy as np
    import yaml

    from pipeline.scene import paper_scene

    monkeypatch.chdir(tmp_path)
    (tmp_path / "params.yaml").write_text(yaml.safe_dump({"scenes": {"short": paper_scene(t_end=0.2)}}))
    assert main(["simulate", "short", "-q"]) == 0
    run_dir = tmp_path / "data" / "short"
    before = {name: (run_dir / name).read_bytes() for name in ("run.json", "trajectory.npz")}

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(np, "savez", full)
    capsys.readouterr()
    assert main(["simulate", "short", "-q", "--set", "t_end=0.3"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "trajectory.npz: cannot be written (No space left on device)" in err[0], err
    assert {name: (run_dir / name).read_bytes() for name in before} == before   # the last good output, whole
    assert sorted(p.name for p in run_dir.iterdir()) == ["run.json", "trajectory.npz"]


@pytest.fixture
def held_elsewhere(tmp_path):
    """A folder whose lock another process holds (until the test ends)."""
    folder = tmp_path / "run"
    folder.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time\nfrom pipeline.io import folder_lock\n"
                               "with folder_lock(sys.argv[1]):\n    print('held', flush=True)\n    time.sleep(60)\n",
                               str(folder)], stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "held"
    yield folder, holder
    holder.kill()
    holder.wait()


def test_a_folder_another_process_writes_is_refused_with_its_pid(held_elsewhere, capsys):
    folder, holder = held_elsewhere
    pid = holder.pid
    with pytest.raises(OutputError, match=rf"run: another euler-disk process \(pid {pid}\) is writing this folder; "
                                          r"wait for it to finish, or use another output folder"):
        with folder_lock(folder):
            pass
    code = main(["simulate", "pseudosteady", "-o", str(folder), "-q", "--set", "t_end=0.2"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and f"(pid {pid})" in err[0]
    assert sorted(p.name for p in folder.iterdir()) == [LOCK_NAME]          # nothing written beside the lock


def test_a_folder_lock_is_reentrant_and_leaves_no_file(tmp_path):
    with folder_lock(tmp_path):
        assert (tmp_path / LOCK_NAME).read_text() == str(os.getpid())
        with folder_lock(tmp_path / "."):                   # the same folder again, in the same thread
            pass
        assert (tmp_path / LOCK_NAME).exists()
    assert not (tmp_path / LOCK_NAME).exists()
    with folder_lock(tmp_path):                             # released: free to take again
        pass


def test_a_lock_is_released_when_its_holder_dies(held_elsewhere):
    folder, holder = held_elsewhere
    holder.kill()
    holder.wait()
    with folder_lock(folder):                               # the stale file is taken over
        assert (folder / LOCK_NAME).read_text() == str(os.getpid())
