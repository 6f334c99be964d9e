"""Side checks of the benchmark: memory, linearity in simulated time, the kernel's profile,
compile times, the machine.
"""
import dataclasses
import gc
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numba
import numpy as np
import scipy

from ... import physics
from ..._numba_cache import kernel
from ...integrate import driver, rk
from ...integrate.steppers import CompiledStepper, ScipyStepper
from ...physics import parameters as P
from ...physics.dynamics import dynamics_at as _dynamics_at
from ...simulation import DISK_BINDINGS, disk_problem, integrate_disk, simulate, trajectory
from .plan import OURS, with_rtol
from .runs import first_run_ours
from .timing import time_rounds


def _traced_peak(fn):
    gc.collect()
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def memory_check(scene, *, tolerances=(1e-6, 1e-12)):
    """tracemalloc peaks of the project vs scipy's DOP853, at two tolerances (two step counts).

    Two parts each: ``integration`` (ours: the compiled loop filling its n_samples x 11
    buffer; scipy: the ``solve_ivp`` call) and ``outputs`` (ours: all of :func:`simulate`;
    scipy: ``solve_ivp`` + :func:`sample_signals` + :func:`budget_checks`, the same outputs).
    The project's working arrays inside the compiled loop (16 x 11 stages, the interpolant)
    are allocated by numba, a few kB whatever the step count, and are not traced.
    """
    for stepper in (CompiledStepper(integrate_disk), ScipyStepper("DOP853")):  # load the kernels untraced
        warm = disk_problem(dataclasses.replace(scene, t_end=1e-3))
        trajectory(warm, driver.run(warm, stepper))
    n = disk_problem(scene).n_samples
    out = {"method": "tracemalloc peak of Python/numpy allocations during one call (numba's fixed-size "
                     "work arrays inside the compiled loop are not traced)",
           "scene": scene.name, "n_samples": n, "state_output_bytes": n * P.N_STATE * 8, "runs": []}
    for rtol in tolerances:
        holder = {}
        peak = _traced_peak(lambda: holder.setdefault("drive", _drive(integrate_disk, with_rtol(scene, rtol))))
        steps = holder["drive"].stats["steps"]
        out["runs"].append({"method": OURS, "part": "integration", "rtol": rtol, "steps": steps, "peak_bytes": peak})
        peak = _traced_peak(lambda: simulate(with_rtol(scene, rtol)))
        out["runs"].append({"method": OURS, "part": "outputs", "rtol": rtol, "steps": steps, "peak_bytes": peak})

        gc.collect()
        tracemalloc.start()
        try:
            problem = disk_problem(with_rtol(scene, rtol))
            sol = driver.run(problem, ScipyStepper("DOP853"))
            integration = tracemalloc.get_traced_memory()[1]
            trajectory(problem, sol)
            outputs = max(integration, tracemalloc.get_traced_memory()[1])
        finally:
            tracemalloc.stop()
        steps = sol.stats["event_calls"]
        del sol
        out["runs"].append({"method": "DOP853", "part": "integration", "rtol": rtol, "steps": steps,
                            "peak_bytes": integration})
        out["runs"].append({"method": "DOP853", "part": "outputs", "rtol": rtol, "steps": steps,
                            "peak_bytes": outputs})
    for part in ("integration", "outputs"):
        ours = [r for r in out["runs"] if r["method"] == OURS and r["part"] == part]
        theirs = [r for r in out["runs"] if r["method"] != OURS and r["part"] == part]
        out[part] = {
            "ours_peak_bytes": [r["peak_bytes"] for r in ours],
            "scipy_peak_bytes": [r["peak_bytes"] for r in theirs],
            "ours_peak_ratio_tight_vs_loose": ours[-1]["peak_bytes"] / ours[0]["peak_bytes"],
            "scipy_peak_ratio_tight_vs_loose": theirs[-1]["peak_bytes"] / theirs[0]["peak_bytes"],
            "steps_ratio_tight_vs_loose": ours[-1]["steps"] / max(1, ours[0]["steps"]),
            "scipy_over_ours": [t["peak_bytes"] / o["peak_bytes"] for o, t in zip(ours, theirs)],
        }
    return out


def linearity_check(scene, *, t_ends=(4.0, 8.0, 16.0), repeats=5):
    """Our run time against simulated time on ``scene``; slope of log(time) vs log(t_stop).

    The durations are timed round-robin (:func:`time_rounds`), as the sweeps are."""
    points = [first_run_ours(dataclasses.replace(scene, t_end=float(t_end)), scene.solver.rtol) for t_end in t_ends]
    rows = []
    for t_end, pt in zip(t_ends, time_rounds(points, max(5, repeats))):
        r = pt.row
        rows.append({"t_end": float(t_end), "t_stop_s": r["t_stop_s"], "stop_reason": r["stop_reason"],
                     "seconds": r["seconds"], "steps": r["steps"], "rhs_evals": r["rhs_evals"],
                     "seconds_per_simulated_s": r["seconds"] / r["t_stop_s"],
                     "us_per_step": 1e6 * r["seconds"] / r["steps"], "runs": r["runs"]})
    x = np.log([r["t_stop_s"] for r in rows])
    slope = lambda key: float(np.polyfit(x, np.log([r[key] for r in rows]), 1)[0])  # noqa: E731
    return {"scene": scene.name, "rtol": scene.solver.rtol, "rows": rows,
            "time_exponent": slope("seconds"), "steps_exponent": slope("steps"),
            "note": "exponent 1 = cost linear in simulated time; us_per_step constant = cost linear in steps"}


@kernel
def _rhs_motion_twice(t, y, p, dydt):
    """:func:`pipeline.physics.rhs` with the dynamics evaluated once more (every extra result
    kept alive, the output unchanged): its extra run time over the real kernel is the
    in-situ cost of the dynamics times the evaluations. (Every result is kept: LLVM may inline the
    dynamics, and an unused result would be optimized away with the work that only it needs.)"""
    udot, velocity, force, power, hold, slip_rate = _dynamics_at(y, physics.knee_rate(y[P.THETADOT], p), p)
    physics.rhs(t, y, p, dydt)
    dydt[P.DISSIPATED] += 0.0 * (sum(udot) + sum(velocity) + sum(force) + power + hold + sum(slip_rate))


@kernel
def _theta_event_only(t, y, dydt, p, g):
    """The stop on theta alone: :func:`pipeline.physics.events` without the lift-off check
    (no friction switch either: the profile's scene has the smooth law)."""
    g[0] = y[P.THETA] - p[P.THETA_MIN]
    for i in range(1, g.shape[0]):
        g[i] = 1.0


_LOOP_MOTION_TWICE = rk.compile_loop("bench_motion_twice", **{**DISK_BINDINGS, "rhs": _rhs_motion_twice})
_LOOP_NO_LIFTOFF = rk.compile_loop("bench_no_liftoff", **{**DISK_BINDINGS, "events": _theta_event_only})


def _drive(loop, scene):
    """Run ``scene`` with a variant of the compiled loop, as :func:`simulate` does: the
    :class:`pipeline.integrate.driver.Solution`."""
    stepper = CompiledStepper(loop, method=scene.solver.method, max_steps=scene.solver.max_steps)
    return driver.run(disk_problem(scene), stepper)


def kernel_profile(scene, *, rtol=None, rounds=7):
    """Where the project's run time goes: ``motion`` vs the lift-off check vs the loop itself.

    Three specializations of the same loop are timed, interleaved, best of ``rounds``: the
    project's kernel, one whose RHS evaluates ``motion`` twice, and one without the lift-off
    event. The differences give motion's in-situ cost per RHS evaluation and the cost of the
    lift-off check; the rest is the loop (stage sums, error norm, dense output, sampling).
    """
    rtol = float(rtol or scene.solver.rtol)
    kernels = {"project": integrate_disk, "motion_twice": _LOOP_MOTION_TWICE, "no_liftoff_check": _LOOP_NO_LIFTOFF}
    scene = with_rtol(scene, rtol)
    compile_s = {name: _drive(kern, dataclasses.replace(scene, t_end=1e-3)).compile_s for name, kern in kernels.items()}
    times = {name: [] for name in kernels}
    stats = {}
    for _ in range(max(1, rounds)):
        for name, kern in kernels.items():
            sol = _drive(kern, scene)
            stats[name] = sol.stats
            times[name].append(sol.run_s)
    best = {name: min(v) for name, v in times.items()}
    steps, rejected, evals = (stats["project"][key] for key in ("steps", "rejected_steps", "rhs_evaluations"))
    motion_s = max(0.0, best["motion_twice"] - best["project"])
    liftoff_s = max(0.0, best["project"] - best["no_liftoff_check"])
    loop_s = best["project"] - motion_s - liftoff_s
    dense_steps = max(0, (evals - 12 * (steps + rejected) - 2) // 3)
    run = best["project"]
    return {
        "scene": scene.name, "rtol": rtol, "rounds": rounds, "seconds_best": best, "seconds_all": times,
        "compile_s": compile_s, "same_steps": stats["project"] == stats["motion_twice"] == stats["no_liftoff_check"],
        "steps": steps, "rejected_steps": rejected, "rhs_evals": evals, "dense_output_steps": dense_steps,
        "rhs_evals_per_step": evals / max(1, steps),
        "us_per_step": 1e6 * run / max(1, steps), "ns_per_rhs_eval_total": 1e9 * run / max(1, evals),
        "motion_ns_per_eval": 1e9 * motion_s / max(1, evals),
        "liftoff_check_ns_per_step": 1e9 * liftoff_s / max(1, steps),
        "share": {"motion": motion_s / run, "liftoff_check": liftoff_s / run, "loop": loop_s / run},
        "note": "motion_twice's second call runs on warm caches, so motion's share is a slight underestimate",
    }


#: Reruns of the main job timed after its cold run (the median is reported).
MAIN_JOB_RERUNS = 3


def main_job_times(params="params.yaml", *, reruns=MAIN_JOB_RERUNS):
    """Wall times of the main job, ``euler-disk run``, on the scenes of ``params`` as a new user
    meets it in a fresh clone: in a new folder with an empty kernel cache (cold: every kernel
    compiled, every stage run, every figure drawn), then again with nothing changed.

    Parameters
    ----------
    params : path-like
        The params file whose scenes run (the project's ``params.yaml``).
    reruns : int, keyword-only
        Runs with nothing changed, timed after the cold one (each must write nothing).

    Returns
    -------
    dict
        ``cold_s``, ``rerun_s`` (median) and ``rerun_all_s``, s; ``jobs`` (worker processes),
        ``scenes``; ``rerun_wrote`` (files the reruns wrote or touched: none is right);
        ``cold_compile_s`` (the loop's compile in the cold run, as its ``run.json`` records it)
        and ``cached_load_s`` (its load from the cache, by one more ``simulate``); or ``skipped``
        with the reason when ``params`` is not there.

    Notes
    -----
    The kernel cache is emptied through ``XDG_CACHE_HOME``, not ``NUMBA_CACHE_DIR``, so that
    librosa's own numba cache (which it keeps with its package, and compiles once per
    environment: about 30 s on 2 cores) stays as the machine has it.
    """
    from ...cli import available_cores
    from ...scene import scene_names

    params = Path(params)
    if not params.is_file():
        return {"skipped": f"no {params} here: run the benchmark from the project's folder"}
    names = scene_names(params)
    with tempfile.TemporaryDirectory(prefix="euler-disk-bench-main-") as tmp:
        tmp = Path(tmp)
        shutil.copy(params, tmp / "params.yaml")
        env = {key: value for key, value in os.environ.items() if key != "NUMBA_CACHE_DIR"}
        env.update(XDG_CACHE_HOME=str(tmp / "cache"), PYTHONWARNINGS="ignore")

        def timed(*args):
            tick = time.perf_counter()
            subprocess.run([sys.executable, "-m", "pipeline", *args, "-q"], cwd=tmp, env=env, capture_output=True,
                           text=True, timeout=1800, check=True)
            return time.perf_counter() - tick

        def stamps():
            return {path.relative_to(tmp).as_posix(): path.stat().st_mtime_ns
                    for folder in ("data", "reports") for path in (tmp / folder).rglob("*")}

        cold = timed("run")
        compiled = max(json.loads((tmp / "data" / name / "run.json").read_text())["solver"]["compile_s"]
                       for name in names)
        before = stamps()
        again = [timed("run") for _ in range(reruns)]
        after = stamps()
        wrote = sorted(name for name in set(before) | set(after) if before.get(name) != after.get(name))
        timed("simulate", names[0], "-o", "load")
        loaded = json.loads((tmp / "load" / "run.json").read_text())["solver"]["compile_s"]
    return {"cold_s": cold, "rerun_s": statistics.median(again), "rerun_all_s": again,
            "jobs": min(available_cores(), len(names)), "scenes": names, "rerun_wrote": wrote,
            "cold_compile_s": compiled, "cached_load_s": loaded}


def machine_info():
    cpu = None
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"python": platform.python_version(), "platform": platform.platform(), "cpu": cpu,
            "cpu_count": os.cpu_count(), "numpy": np.__version__, "scipy": scipy.__version__,
            "numba": numba.__version__, "load_average_start": load_average()}


def load_average():
    try:
        return list(os.getloadavg())
    except OSError:
        return None
