"""Bad input through the real CLI: one line naming the field and the fix, exit code 2,
existing outputs untouched. Interrupted runs leave nothing a later stage would take as valid."""
import os
import signal
import subprocess
import sys
import time

import pytest
import yaml

from pipeline.cli import main
from pipeline.io import LOCK_NAME

from conftest import DELETE, with_changes

GOOD = {
    "disk": {"E": 193e9, "rho": 7860, "nu": 0.3, "R": 0.5, "c": 0.01},
    "g": 9.81,
    "dissipation": {"d": [30, 3, 0], "beta": 100},
    "initial": {"kind": "pseudosteady", "theta_deg": 20, "b": 0.0, "P": [1.0, 1.0]},
    "t_end": 0.2,
}
STATE = {"kind": "state", "q": [0.0, 0.0, 0.1, 0.0, 0.3490658503988659, 0.0, 0.0],
         "qdot": [0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0]}


def changed(path, value):
    """GOOD with ``path`` (dotted) set to ``value``; a value of DELETE removes the key."""
    return with_changes(GOOD, {path: value})


SCENES = [
    ("missing E", changed("disk.E", DELETE), "disk.E"),
    ("missing disk", changed("disk", DELETE), "disk"),
    ("missing t_end", changed("t_end", DELETE), "t_end"),
    ("unknown key with did-you-mean", changed("disk.Rr", 1.0), "did you mean 'R'"),
    ("unknown top-level key", changed("dissipaton", {}), "dissipaton"),
    ("E a list", changed("disk.E", [1, 2]), "disk.E"),
    ("E text", changed("disk.E", "steel"), "disk.E"),
    ("E NaN", changed("disk.E", float("nan")), "disk.E"),
    ("E inf", changed("disk.E", float("inf")), "disk.E"),
    ("E bool", changed("disk.E", True), "disk.E"),
    ("E zero", changed("disk.E", 0), "disk.E"),
    ("rho negative", changed("disk.rho", -7860), "disk.rho"),
    ("R zero", changed("disk.R", 0), "disk.R"),
    ("c negative", changed("disk.c", -0.01), "disk.c"),
    ("nu 0.5", changed("disk.nu", 0.5), "disk.nu"),
    ("nu -1", changed("disk.nu", -1.0), "disk.nu"),
    ("g zero", changed("g", 0), "g"),
    ("beta negative", changed("dissipation.beta", -1), "dissipation.beta"),
    ("d two values", changed("dissipation.d", [1, 2]), "dissipation.d"),
    ("d negative", changed("dissipation.d", [-1, 0, 0]), "dissipation.d"),
    ("rolling resistance negative", changed("dissipation.rolling_resistance", -1e-6),
     "dissipation.rolling_resistance"),
    ("rolling resistance beyond R", changed("dissipation.rolling_resistance", 0.6), "dissipation.rolling_resistance"),
    ("air viscosity beyond 1 Pa s", changed("dissipation.air_viscosity", 2.0), "dissipation.air_viscosity"),
    ("theta 0", changed("initial.theta_deg", 0), "initial.theta_deg"),
    ("theta 90", changed("initial.theta_deg", 90), "initial.theta_deg"),
    ("theta 120", changed("initial.theta_deg", 120), "initial.theta_deg"),
    ("b below the pseudosteady bound", changed("initial.b", -0.1), "initial.b"),
    ("unknown initial kind", changed("initial.kind", "spin"), "initial.kind"),
    ("axis_spin without omega", changed("initial", {"kind": "axis_spin", "theta_deg": 20}), "initial.omega"),
    ("axis_spin omega zero", changed("initial", {"kind": "axis_spin", "theta_deg": 20, "omega": 0}),
     "initial.omega"),
    ("state off the table", changed("initial", STATE), "initial.q[2]"),
    ("t_end zero", changed("t_end", 0), "t_end"),
    ("t_end negative", changed("t_end", -5), "t_end"),
    ("friction law unknown", changed("friction", {"sign": "viscous"}), "friction.sign"),
    ("friction width zero", changed("friction", {"width": 0}), "friction.width"),
    ("rtol zero", changed("solver", {"rtol": 0}), "solver.rtol"),
    ("rtol too loose", changed("solver", {"rtol": 0.5}), "solver.rtol"),
    ("mu negative", changed("mu", [-0.1]), "mu"),
    ("model unknown", changed("model", "elastic"), "model"),
    ("store an unknown signal", changed("solver", {"store": ["theta", "omega"]}), "solver.store[1]: unknown signal"),
    ("store a slip without sliding", changed("solver", {"store": ["slip_x"]}), "solver.store[0]"),
    ("store lacking what natural reads", changed("solver", {"store": ["w1", "theta", "phidot", "psidot", "Fx", "Fy",
                                                                      "Fz"]}),
     "solver.store: lacks thetadot, which analysis natural reads"),
]


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "params.yaml").write_text(yaml.safe_dump({"scenes": {"good": GOOD}}))
    out = tmp_path / "out"
    out.mkdir()
    (out / "run.json").write_text("previous")
    (out / "trajectory.npz").write_bytes(b"previous")
    return tmp_path


def check_refused(capsys, workdir, argv, field):
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and err[0].startswith("error: ") and field in err[0], err
    out = workdir / "out"
    assert sorted(p.name for p in out.iterdir()) == ["run.json", "trajectory.npz"]
    assert (out / "run.json").read_text() == "previous" and (out / "trajectory.npz").read_bytes() == b"previous"


@pytest.mark.parametrize("scene, field", [(s, f) for _, s, f in SCENES], ids=[n for n, _, _ in SCENES])
def test_bad_scene_file(capsys, workdir, scene, field):
    (workdir / "bad.yaml").write_text(yaml.safe_dump(scene))
    check_refused(capsys, workdir, ["simulate", "bad.yaml", "-o", "out", "-q"], field)


@pytest.mark.parametrize("argv, field", [
    (["simulate", "nosuch", "-o", "out"], "nosuch"),
    (["simulate", "good", "-o", "out", "--set", "disk.E=-3"], "disk.E"),
    (["simulate", "good", "-o", "out", "--set", "disk.Ee=3"], "disk.Ee"),
    (["simulate", "good", "-o", "out", "--set", "nonsense"], "nonsense"),
    (["simulate", "good", "-o", "out", "--fs", "-5"], "--fs"),
    (["simulate", "good", "-o", "out", "--fs", "nan"], "--fs"),
    (["simulate", "good", "-o", "out", "--params", "missing.yaml"], "missing.yaml"),
    (["simulate", "good", "-o", "/proc/cannot/write"], "-o"),
], ids=["missing scene", "bad override value", "bad override path", "override without =", "negative fs",
        "NaN fs", "missing params file", "unwritable output"])
def test_bad_command_line(capsys, workdir, argv, field):
    with pytest.raises(SystemExit) if "--fs" in argv else _no_exit() as caught:
        code = main(argv)
    if "--fs" in argv:
        assert caught.value.code == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and field in err[0]
        return
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and field in err[0], err
    assert (workdir / "out" / "run.json").read_text() == "previous"


@pytest.mark.parametrize("argv, option", [
    (["stress", "--seed", "-1"], "--seed"),
    (["stress", "--fuzz", "many"], "--fuzz"),
    (["bench", "--repeats", "0"], "--repeats"),
    (["sweep", "spec.yaml", "--workers", "0"], "--workers"),
])
def test_counts_and_seeds_are_whole_numbers_in_range(capsys, workdir, argv, option):
    with pytest.raises(SystemExit) as caught:
        main(argv + ["-o", "study"])
    err = capsys.readouterr().err.strip().splitlines()
    assert caught.value.code == 2 and len(err) == 1 and f"argument {option}: expected a whole number" in err[0], err
    assert not (workdir / "study").exists()


def test_more_workers_than_cores_needs_oversubscribe(capsys, workdir):
    code = main(["sweep", "spec.yaml", "--workers", str(2 * (os.cpu_count() or 1)), "-o", "study"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--workers:" in err[0] and "--oversubscribe" in err[0], err
    assert not (workdir / "study").exists()


class _no_exit:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def test_malformed_yaml_names_the_file_and_line(capsys, workdir):
    (workdir / "broken.yaml").write_text("disk: {E: 1e9\nt_end: 3\n")
    check_refused(capsys, workdir, ["simulate", "broken.yaml", "-o", "out"], "broken.yaml")


def _alias_bomb(levels, width=9):
    """A few hundred bytes that expand to width**levels values."""
    lines = [f"l0: &l0 [{', '.join(['x'] * width)}]"]
    lines += [f"l{k}: &l{k} [{', '.join([f'*l{k - 1}'] * width)}]" for k in range(1, levels)]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("text, problem", [
    (_alias_bomb(7), "YAML of more than 100,000 values once its aliases are expanded"),
    ("disk: " + "[" * 900 + "]" * 900 + "\n", "YAML nested deeper than 32 levels"),
    ("a: &a [1, *a]\n", "YAML with a recursive alias"),
    ("t_end: [" + "1, " * 400_000 + "1]\n", "a YAML file of more than 1,000,000 bytes"),
], ids=["alias bomb", "deep nesting", "recursive alias", "oversized file"])
def test_yaml_beyond_its_bounds_is_refused_in_one_line(capsys, workdir, text, problem):
    """Inputs that would expand, recurse or parse for minutes stop at load, naming the file."""
    (workdir / "bomb.yaml").write_text(text)
    tick = time.perf_counter()
    check_refused(capsys, workdir, ["simulate", "bomb.yaml", "-o", "out", "-q"], f"bomb.yaml: {problem}")
    assert time.perf_counter() - tick < 5.0


def test_a_deep_override_value_is_refused_in_one_line(capsys, workdir):
    check_refused(capsys, workdir, ["simulate", "good", "-o", "out", "--set", "t_end=" + "[" * 50 + "]" * 50],
                  "nested deeper than 32 levels")


def test_thick_disk_is_a_warning_not_an_error(capsys, workdir):
    (workdir / "thick.yaml").write_text(yaml.safe_dump(changed("disk.c", 0.1)))
    assert main(["simulate", "thick.yaml", "-o", "thick", "-q"]) == 0
    err = capsys.readouterr().err
    assert "warning:" in err and "c/R" in err
    assert (workdir / "thick" / "run.json").exists()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL], ids=["SIGINT", "SIGTERM", "SIGKILL"])
def test_interrupted_run_leaves_the_previous_outputs_whole(workdir, sig):
    slow = changed("friction", {"width": 1e-9})  # stiff, and DOP853 alone: minutes of stepping
    slow["t_end"] = 200
    slow.setdefault("solver", {})["method"] = "dop853"
    (workdir / "slow.yaml").write_text(yaml.safe_dump(slow))
    # Ctrl-C's default restored: a suite started in the background (``pytest &``) hands its
    # children SIGINT ignored, and Python then leaves it so.
    proc = subprocess.Popen([sys.executable, "-m", "pipeline", "simulate", "slow.yaml", "-o", "out"],
                            cwd=workdir, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    line = proc.stderr.readline()  # the first progress line: integration has started
    assert "simulate" in line, line
    time.sleep(0.3)
    os.kill(proc.pid, sig)
    tick = time.perf_counter()
    proc.wait(timeout=60)
    assert proc.returncode != 0
    if sig != signal.SIGKILL:  # acted on between compiled chunks (~0.1 s each), with the exit code named
        assert proc.returncode == {signal.SIGINT: 130, signal.SIGTERM: 143}[sig]
        assert time.perf_counter() - tick < 1.5
        assert ("interrupted" if sig == signal.SIGINT else "terminated") in proc.stderr.read()
    out = workdir / "out"
    left = sorted(p.name for p in out.iterdir())
    if sig == signal.SIGKILL:  # no handler runs: the folder's lock file stays (its lock went with the process)
        left.remove(LOCK_NAME)
    assert left == ["run.json", "trajectory.npz"]
    assert (out / "run.json").read_text() == "previous"
