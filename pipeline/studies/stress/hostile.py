"""Hostile input: cases thrown at the command line as a hostile user would, and their outcomes.

Each case is a command run in a fresh process in a scratch folder (with the files it needs),
bounded in time, and classified by what it did: ``refused`` (exit 2 with one error line),
``ran`` (exit 0), ``traceback`` (a Python traceback on stderr), ``hang`` (past its time bound)
or ``other`` (any other exit). Every case states the outcome a user should see; the section
counts the cases and those that did otherwise.
"""
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from ...scene import paper_scene

#: Seconds a case may take before it counts as a hang (the scheduler case waits 3 s of them).
CASE_TIMEOUT_S = 60.0


def _alias_bomb(levels=8, width=9):
    lines = [f"l0: &l0 [{', '.join(['x'] * width)}]"]
    lines += [f"l{k}: &l{k} [{', '.join([f'*l{k - 1}'] * width)}]" for k in range(1, levels)]
    return "\n".join(lines) + "\n"


def _scene(**changes):
    return yaml.safe_dump({**paper_scene(t_end=0.2), **changes})


def cases():
    """``[(name, files, argv list, expected outcome)]``: ``files`` maps names to texts written first;
    ``argv`` is a list of commands run in order (the case's outcome is the last one's); a command
    ``["edit", NAME, PATH]`` applies the edit :data:`EDITS` ``[NAME]`` to a file in between."""
    sim = ["simulate", "pseudosteady", "-o", "out", "-q", "--params", "params.yaml", "--set"]
    beyond = ["solver.rtol=1e-160", "solver.rtol=1e-150", "dissipation.d=[0,0,1e150]", "g=1e100",
              "initial.b=1e300", "friction.width=1e-100", "disk.rho=1e-300", "disk.c=1e-120",
              "initial.theta_deg=1e-298", "disk.E=1e300", "t_end=1e6", "initial.theta_deg=0.5",
              "solver.fs=1e9", "t_end=nan", "disk.nu=0.5", "name=../../x"]
    params = {"params.yaml": yaml.safe_dump({"scenes": {"pseudosteady": paper_scene(t_end=0.2)}})}
    out = [(f"--set {o}", params, [sim + [o]], "refused") for o in beyond]
    out += [
        ("--set phi_deg=1e300 (reduced)", params, [sim + ["initial.phi_deg=1e300"]], "ran"),
        ("alias bomb", {"bomb.yaml": _alias_bomb()}, [["simulate", "bomb.yaml", "-q"]], "refused"),
        ("900 nested brackets", {"deep.yaml": "t_end: " + "[" * 900 + "]" * 900 + "\n"},
         [["simulate", "deep.yaml", "-q"]], "refused"),
        ("recursive alias", {"loop.yaml": "a: &a [1, *a]\n"}, [["simulate", "loop.yaml", "-q"]], "refused"),
        ("10 MB list", {"big.yaml": "t_end: [" + "1, " * 3_500_000 + "1]\n"}, [["simulate", "big.yaml", "-q"]],
         "refused"),
        ("duplicate key", {"dup.yaml": _scene() + "t_end: 3\n"}, [["simulate", "dup.yaml", "-q"]], "refused"),
        ("scene name /abs/path", {"abs.yaml": _scene(name="/abs/path")}, [["simulate", "abs.yaml", "-q"]],
         "refused"),
        ("compare -o a folder", {"taken/.keep": ""}, [["compare", "a", "b", "-o", "taken"]], "refused"),
        ("compare -o /dev/null", {}, [["compare", "a", "b", "-o", "/dev/null"]], "refused"),
        ("stress --seed -1", {}, [["stress", "--seed", "-1"]], "refused"),
        ("bench --repeats 0", {}, [["bench", "--repeats", "0"]], "refused"),
        ("sweep --workers 0", {}, [["sweep", "spec.yaml", "--workers", "0"]], "refused"),
        ("sweep --workers beyond the cores", {}, [["sweep", "spec.yaml", "--workers", str(4 * (os.cpu_count() or 1))]],
         "refused"),
        ("sweep at an unreachable scheduler", {**params, "spec.yaml": yaml.safe_dump(
            {"base": "pseudosteady", "grid": {"disk.E": [1e11]}})},
         [["sweep", "spec.yaml", "--scheduler", "tcp://127.0.0.1:1", "-o", "sw"]], "refused"),
        ("sweep of 10^6 scenes", {**params, "spec.yaml": yaml.safe_dump(
            {"base": "pseudosteady", "grid": {"disk.E": [1e11] * 1000, "disk.rho": [7860] * 1000}})},
         [["sweep", "spec.yaml", "-o", "sw"]], "refused"),
        ("one-sample run through every stage", params,
         [sim + ["t_end=1e-9"], ["analyze", "out"], ["render", "out", "-q"],
          ["report", "out", "--data", ".", "-o", "rep", "--params", "params.yaml", "--no-index"]], "ran"),
        ("state start with phi = 1e300 rad (ends as constraint_residual)", params,
         [sim + ["initial={kind: state, q: [0, 0, 0.14776010333066977, 1e300, 0.3, 0, 0], "
                 "qdot: [0.2748436740445789, 0.39067621722007473, 0, 1, 0, 0, 0]}"]], "ran"),
        ("render with audio.settle_s 1e300", params,
         [sim + ["audio.settle_s=1e300"], ["analyze", "out"], ["render", "out", "-q"]], "refused"),
        ("analyze a truncated trajectory", params,
         [sim + ["t_end=0.2"], ["edit", "truncate", "out/trajectory.npz"], ["analyze", "out"]], "refused"),
        ("report an analysis of another trajectory", params,
         [sim + ["t_end=0.2"], ["analyze", "out"], sim + ["disk.E=96.5e9"],
          ["report", "out", "--data", ".", "-o", "rep", "--params", "params.yaml", "--no-index"]], "refused"),
        ("report an edited WAV", params,
         [sim + ["t_end=0.2"], ["analyze", "out"], ["render", "out", "-q"], ["edit", "halve", "out/audio/physical.wav"],
          ["report", "out", "--data", ".", "-o", "rep", "--params", "params.yaml", "--no-index"]], "refused"),
        ("audio.json naming /etc/hostname", params,
         [sim + ["t_end=0.2"], ["analyze", "out"], ["render", "out", "-q"],
          ["edit", "escape", "out/audio.json"],
          ["report", "out", "--data", ".", "-o", "rep", "--params", "params.yaml", "--no-index"]], "refused"),
    ]
    return out


def _escape(path):
    """Point the first file entry of an ``audio.json`` outside the run."""
    import json
    record = json.loads(path.read_text())
    record["files"][0]["path"] = "../../../etc/hostname"
    path.write_text(json.dumps(record))


def _halve(path):
    """Halve the samples of a WAV file (an edit by hand)."""
    import soundfile
    y, rate = soundfile.read(str(path))
    soundfile.write(str(path), 0.5 * y, rate, subtype="PCM_24")


#: The hostile edits a case may make between its commands (``["edit", NAME, PATH]``).
EDITS = {"escape": _escape, "halve": _halve, "truncate": lambda path: path.write_bytes(b"")}


def _outcome(code, stderr, seconds):
    if seconds is None:
        return "hang"
    if "Traceback (most recent call last)" in stderr:
        return "traceback"
    errors = [line for line in stderr.strip().splitlines() if line.startswith("error: ")]
    if code == 2 and len(errors) == 1:  # progress lines may precede the one error line
        return "refused"
    return "ran" if code == 0 else "other"


def run_case(name, files, commands, expected, *, timeout=CASE_TIMEOUT_S):
    """Run one case in a scratch folder; its record (``outcome``, ``as_expected``, the last line)."""
    folder = Path(tempfile.mkdtemp(prefix="euler-disk-hostile-"))
    try:
        for rel, text in files.items():
            (folder / rel).parent.mkdir(parents=True, exist_ok=True)
            (folder / rel).write_text(text)
        code, stderr, seconds = 0, "", 0.0
        for argv in commands:
            if argv[0] == "edit":
                EDITS[argv[1]](folder / argv[2])
                continue
            tick = time.perf_counter()
            try:
                proc = subprocess.run([sys.executable, "-m", "pipeline", *argv], cwd=folder, capture_output=True,
                                      text=True, timeout=timeout, env=dict(os.environ, PYTHONWARNINGS="ignore"))
                code, stderr, seconds = proc.returncode, proc.stderr, seconds + time.perf_counter() - tick
            except subprocess.TimeoutExpired:
                code, stderr, seconds = None, "", None
                break
            if code != 0:
                break
        outcome = _outcome(code, stderr, seconds)
        last = (stderr.strip().splitlines() or [""])[-1][:300]
        return {"case": name, "expected": expected, "outcome": outcome, "as_expected": outcome == expected,
                "exit_code": code, "seconds": seconds, "message": last}
    finally:
        shutil.rmtree(folder, ignore_errors=True)


#: The cases of a quick run: one of each kind that is fast.
QUICK_CASES = ("--set solver.rtol=1e-160", "--set t_end=1e6", "alias bomb", "compare -o /dev/null",
               "stress --seed -1")


def hostile_section(*, quick=False, progress=None):
    """Every case of :func:`cases` (:data:`QUICK_CASES` with ``quick``): records and counts."""
    say = progress or (lambda msg: None)
    chosen = [c for c in cases() if not quick or c[0] in QUICK_CASES]
    records = []
    for name, files, commands, expected in chosen:
        records.append(run_case(name, files, commands, expected))
        r = records[-1]
        say(f"hostile: {name}: {r['outcome']}{'' if r['as_expected'] else ' (expected ' + expected + ')'}")
    counts = {}
    for r in records:
        counts[r["outcome"]] = counts.get(r["outcome"], 0) + 1
    return {"cases": len(records), "outcomes": counts, "as_expected": sum(r["as_expected"] for r in records),
            "unexpected": [r["case"] for r in records if not r["as_expected"]], "rows": records,
            "time_bound_s": CASE_TIMEOUT_S}
