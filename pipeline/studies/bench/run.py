"""The benchmark's entry point: :func:`run_bench` runs the scenes and the side checks and writes
the record.
"""
import dataclasses
import time
from pathlib import Path

from ...io import write_json
from ...report.docs import unreached_reason
from ...simulation import simulate
from .checks import kernel_profile, linearity_check, load_average, machine_info, main_job_times, memory_check
from .plan import (CHECK_RUN_CAP_S, FAILED_IN_A_ROW, FULL_TOLERANCES, METHODS, QUICK_METHODS, QUICK_T_END, QUICK_TOLERANCES,
                   REF_RTOL, SCIPY_CAP_S, SCIPY_RUN_CAP_S, STIFF_EXPLICIT_RUN_CAP_S, bench_scenes)
from .plots import plot
from .scoring import ERROR_SIGNALS, MIN_SPAN, TARGETS, target_key
from .work_precision import bench_scene


def _tolerance_grid(tolerances, quick):
    base = QUICK_TOLERANCES if quick else FULL_TOLERANCES
    if tolerances is None:
        return {m: list(base[m]) for m in METHODS}
    if isinstance(tolerances, dict):
        return {m: [float(t) for t in tolerances.get(m, base[m])] for m in METHODS}
    return {m: [float(t) for t in tolerances] for m in METHODS}


def _estimate(value):
    return "none (its check did not finish)" if value is None else f"{value:.1e}"


def summary_lines(result):
    """One line per scene: the speedup at each matched error."""
    lines = []
    for name, rec in result["scenes"].items():
        parts = []
        for key, ratio in rec["speedup_vs_scipy"].items():
            d = rec["speedup_detail"][key]
            if ratio is None:
                parts.append(f"{key}: n/a ({unreached_reason(d, rec['reference']['error_estimate'], key)})")
            else:
                flag = "" if d["bound"] is None else f", {d['bound'].split(' (')[0]}"
                parts.append(f"{key}: {ratio:.1f}x vs {d['fastest_scipy']}{flag}")
        gain = ", ".join(f"{k}: {'n/a' if v is None else f'{v:.2f}x'}"
                         for k, v in rec["speedup_vs_dop853_only"].items())
        compiled = ", ".join(
            f"{k}: " + ("n/a" if v is None else f"{v:.1f}x vs {rec['speedup_vs_compiled_detail'][k]['fastest_compiled']}")
            for k, v in rec["speedup_vs_compiled"].items())
        lines.append(f"{name}: speedup at matched error " + "; ".join(parts)
                     + f" [reference error estimate {_estimate(rec['reference']['error_estimate'])}]"
                     + f"; vs compiled peers: {compiled}; auto vs DOP853 only: {gain}")
    return lines


def side_lines(result):
    """Main job, compile, memory, linearity and profile results, one line each."""
    c, m, lin, prof = result["compile_s"], result["memory"], result["linearity"], result["profile"]
    job = result["main_job"]
    fmt = lambda v: "n/a" if v is None else f"{v:.2f} s"  # noqa: E731
    mi = m["integration"]
    return [
        (f"main job (euler-disk run, {len(job['scenes'])} scenes, -j {job['jobs']}): cold {fmt(job['cold_s'])}, "
         f"rerun with nothing changed {fmt(job['rerun_s'])} ({len(job['rerun_wrote'])} files written)"
         if "skipped" not in job else f"main job: not measured ({job['skipped']})"),
        f"compile: this process {fmt(c['this_process_s'])}, cold {fmt(c['cold_compile_s'])}, "
        f"cached load {fmt(c['cached_load_s'])}",
        f"memory ({m['scene']}, {m['n_samples']} samples, steps x{mi['steps_ratio_tight_vs_loose']:.2f}): "
        f"integration ours {[round(b / 1e6, 2) for b in mi['ours_peak_bytes']]} MB, scipy DOP853 "
        f"{[round(b / 1e6, 2) for b in mi['scipy_peak_bytes']]} MB; with signals and checks "
        f"{[round(b / 1e6, 1) for b in m['outputs']['ours_peak_bytes']]} vs "
        f"{[round(b / 1e6, 1) for b in m['outputs']['scipy_peak_bytes']]} MB",
        f"linearity ({lin['scene']}): " + ", ".join(
            f"t_stop {r['t_stop_s']:.2f} s: {1e3 * r['seconds']:.1f} ms, {r['steps']} steps, {r['us_per_step']:.2f} us/step"
            for r in lin["rows"]) + f"; exponent time {lin['time_exponent']:.2f}, steps {lin['steps_exponent']:.2f}",
        f"profile ({prof['scene']}, rtol {prof['rtol']:g}): {prof['us_per_step']:.2f} us/step, "
        f"{prof['rhs_evals_per_step']:.1f} RHS/step; motion {prof['share']['motion']:.0%} "
        f"({prof['motion_ns_per_eval']:.0f} ns/eval), lift-off check {prof['share']['liftoff_check']:.0%}, "
        f"loop {prof['share']['loop']:.0%}"
        + (f"; scipy DOP853 {prof['scipy_dop853_us_per_step']:.1f} us/step" if "scipy_dop853_us_per_step" in prof else ""),
    ]


def run_bench(*, scenes=None, out_dir="reports/bench", tolerances=None, methods=None, repeats=5, quick=False,
              progress=None):
    """Run the work-precision benchmark; write ``work_precision.json`` and ``.png`` into ``out_dir``.

    Parameters
    ----------
    scenes : None, list or dict, optional
        Scenes to run (see :func:`bench_scenes`); default all of :data:`BENCH_SCENES`
        (:data:`QUICK_SCENES` with ``quick``).
    out_dir : str or Path
        Output folder, created if missing.
    tolerances : None, list or dict, optional
        rtol grid for every method (a list) or per method (a dict keyed by ``"ours"`` and
        the scipy method names); default :data:`FULL_TOLERANCES` (:data:`QUICK_TOLERANCES`
        with ``quick``).
    methods : sequence of str, optional
        The methods run (default :data:`METHODS`; :data:`QUICK_METHODS` with ``quick``).
    repeats : int
        Timed runs per configuration (the median is reported; slow runs are
        repeated less, see :func:`run_repeats`).
    quick : bool
        About a minute: the paper's scene, 3 tolerances, ours and the fastest peers, at most 2
        repeats, no Radau check, the side checks on the first :data:`QUICK_T_END` s, no main job.
    progress : callable, optional
        Called with one line of text per step of the benchmark and for the summary.

    Returns
    -------
    dict
        The JSON record.
    """
    say = progress or (lambda msg: None)
    started = time.perf_counter()
    if quick:
        repeats = min(repeats, 2)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    chosen = bench_scenes(scenes, quick=quick)
    grid = _tolerance_grid(tolerances, quick)
    methods = tuple(methods or (QUICK_METHODS if quick else METHODS))

    first = simulate(dataclasses.replace(next(iter(chosen.values())), t_end=0.01))  # compile or load, untimed
    first_call_s = first.stats["compile_s"]
    say(f"kernel ready (compile or cache load) in {first_call_s:.2f} s")

    result = {
        "benchmark": "work-precision", "quick": bool(quick), "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "machine": machine_info(),
        "settings": {
            "repeats": repeats, "methods": list(methods), "tolerances": grid, "error_signals": list(ERROR_SIGNALS),
            "targets": [target_key(t) for t in TARGETS], "reference_rtol": REF_RTOL,
            "scipy_cap_s": SCIPY_CAP_S, "scipy_run_cap_s": SCIPY_RUN_CAP_S,
            "stiff_explicit_run_cap_s": STIFF_EXPLICIT_RUN_CAP_S, "check_run_cap_s": CHECK_RUN_CAP_S,
            "failed_in_a_row": FAILED_IN_A_ROW, "min_span": MIN_SPAN,
            "error": "per signal max_k |x_k - x_ref,k| / max_k |x_ref,k| over the samples both runs hold; "
                     "the run's error is the max over the signals",
            "seconds": "ours: median of stats['run_s'] (kernel compiled/loaded before); scipy: median wall time "
                       "of the solve_ivp call (same compiled RHS, wrapped as f(t, y)); sampling the signals "
                       "is excluded for both",
            "rhs_evals": "ours: stats['rhs_evaluations'], including the rhs at each trial point while an "
                         "event is located (the events read the rates); scipy: calls of f(t, y), including "
                         "finite-difference Jacobians, its event calls not counted",
            "speedup": "fastest scipy method's cost at the error over ours, both interpolated log-log along "
                       "their Pareto fronts; null where a method does not reach the error; speedup_vs_compiled "
                       "the same against the fastest compiled peer",
            "compiled_peers": "numbalsoda's LSODA (Fortran) and DOP853 (C++) calling the same compiled RHS as a "
                              "numba cfunc (no Python per step) on states scaled by atol / rtol, so that their "
                              "scalar atol is the same per-component error test; numbalsoda locates no events: "
                              "it integrates 4096 samples per call and stops at the first sample past theta_min "
                              "(its seconds include that call), and it cannot run the exact friction law",
            "scipy_events": "theta_min (terminal), as the project's stop, and with the exact friction law the "
                            "switch events of the active terms (one solve_ivp call per segment); the project's "
                            "lift-off check is not replicated (no benchmark scene lifts off: see each "
                            "reference's stop_reason)",
        },
        "scenes": {},
    }
    for name, scene in chosen.items():
        say(f"{name}: t_end {scene.t_end:g} s")
        result["scenes"][name] = bench_scene(scene, tolerances=grid, repeats=repeats, quick=quick, methods=methods,
                                             progress=progress)

    # The side checks: on the smooth scene, where scipy's explicit methods finish (with --quick,
    # its first QUICK_T_END s), and the profile on the paper's scene.
    side = {**({} if chosen.get("smooth") else bench_scenes(["smooth"])), **chosen}
    side = {name: dataclasses.replace(scene, t_end=min(scene.t_end, QUICK_T_END)) if quick else scene
            for name, scene in side.items()}
    mem_scene = lin_scene = side["smooth"]
    say("memory check")
    result["memory"] = memory_check(mem_scene)
    t_ends = (0.125, 0.25, 0.5) if quick else (4.0, 8.0, 16.0)
    say("linearity check")
    result["linearity"] = linearity_check(lin_scene, t_ends=t_ends, repeats=repeats)
    say("kernel profile")
    prof_scene = side.get("pseudosteady") or next(iter(chosen.values()))
    result["profile"] = kernel_profile(prof_scene, rounds=3 if quick else 7)
    dop = [r for r in result["scenes"][prof_scene.name]["methods"].get("DOP853", {}).get("rows", [])
           if r["tolerance"] == result["profile"]["rtol"]]
    if dop:  # same algorithm and tolerances: scipy takes (nearly) our steps, see the RHS counts
        prof = result["profile"]
        prof["scipy_dop853_rhs_evals"] = dop[0]["rhs_evals"]
        prof["scipy_dop853_us_per_step"] = 1e6 * dop[0]["seconds_min"] / max(1, prof["steps"])
        prof["scipy_dop853_ns_per_rhs_eval_total"] = 1e9 * dop[0]["seconds_min"] / max(1, dop[0]["rhs_evals"])
    if quick:
        result["main_job"] = {"skipped": "not with --quick"}
    else:
        say("main job: euler-disk run, cold and again")
        result["main_job"] = main_job_times()
    job = result["main_job"]
    result["compile_s"] = {"this_process_s": first_call_s, "cold_compile_s": job.get("cold_compile_s"),
                           "cached_load_s": job.get("cached_load_s")}
    result["total_s"] = time.perf_counter() - started
    result["machine"]["load_average_end"] = load_average()

    write_json(out_dir / "work_precision.json", result)
    plot(result, out_dir / "work_precision.png")
    for line in summary_lines(result) + side_lines(result):
        say(line)
    say(f"wrote {out_dir / 'work_precision.json'} and {out_dir / 'work_precision.png'} "
        f"in {result['total_s']:.0f} s")
    return result
