"""One scene's work-precision sweep: every method over its tolerances, scored and timed."""
from ...simulation import sample_rate
from .plan import (COMPILED_METHODS, EXPLICIT_SCIPY_METHODS, FAILED_IN_A_ROW, METHODS, OURS, OURS_EXPLICIT,
                   PEER_METHODS, PROJECT_METHODS, SCIPY_CAP_S, SCIPY_RUN_CAP_S, STIFF_EXPLICIT_RUN_CAP_S)
from .runs import first_run_ours, first_run_peer, peer_unavailable, reference
from .scoring import TARGETS, cost_at_error, score, speedups, target_key
from .timing import set_medians, time_rounds


def bench_scene(scene, *, tolerances, repeats, quick, methods=METHODS, progress=None):
    """Reference, sweeps and speedups of one scene (the scene's JSON record); ``methods`` are
    the ones run (:data:`pipeline.studies.bench.plan.METHODS` by default), the others recorded
    as not run."""
    say = progress or (lambda msg: None)
    ref, ref_info = reference(scene, quick=quick, progress=progress)
    cap, floor = SCIPY_CAP_S, ref_info["error_estimate"]
    stiff = ref_info["implicit_steps"] > 0
    run_methods, methods, ours_points = methods, {}, []
    for method in METHODS:
        kind = ("project" if method in PROJECT_METHODS else
                "numbalsoda (compiled, the RHS as a C function)" if method in COMPILED_METHODS else
                "scipy.integrate.solve_ivp")
        unavailable = peer_unavailable(scene, method) or (None if method in run_methods else "not in this run's methods")
        if unavailable:
            say(f"{scene.name}: {method} not run: {unavailable}")
            methods[method] = {"kind": kind, "rows": [], "skipped": [], "unavailable": unavailable}
            continue
        points, skipped, ended, failed = [], [], None, 0
        run_cap = STIFF_EXPLICIT_RUN_CAP_S if stiff and method in EXPLICIT_SCIPY_METHODS else SCIPY_RUN_CAP_S
        for rtol in tolerances[method]:
            if ended is not None:  # the sweep's tighter tolerances cannot tell more
                skipped.append({"tolerance": rtol, "reason": ended})
                continue
            if method in PROJECT_METHODS:
                pt = first_run_ours(scene, rtol, method=PROJECT_METHODS[method])
            else:
                pt = first_run_peer(scene, method, rtol, wall_cap=run_cap)
            row = score(pt.row, pt.signals, ref)
            pt.signals = None  # scored: the timing rounds need only the row
            failed = 0 if row["valid"] else failed + 1
            if method not in PROJECT_METHODS and row["seconds_all"][0] > cap:  # ours' few points all run
                ended = f"previous tolerance took {row['seconds_all'][0]:.1f} s > {cap:g} s"
            elif method not in PROJECT_METHODS and failed >= FAILED_IN_A_ROW:
                ended = f"the last {failed} tolerances failed ({row['stop_reason']})"
            elif row["valid"] and floor is not None and row["error"] < floor:  # tighter runs cannot be scored
                ended = (f"a looser tolerance's error ({row['error']:.1e}) is already below the reference's "
                         f"error estimate ({floor:.1e})")
            points.append(pt)
            say(f"{scene.name}: {method:6s} rtol {rtol:.1e}: error {row['error']:.2e}, {row['seconds_all'][0]:.4f} s "
                f"(first run), {row['rhs_evals']} RHS evaluations"
                f"{'' if row['valid'] else ' (INVALID: ' + row['stop_reason'] + ')'}")
        time_rounds(points, repeats)
        say(f"{scene.name}: {method:6s} timed: " + ", ".join(f"{pt.row['tolerance']:.0e} {pt.row['seconds']:.4f} s"
                                                           for pt in points))
        if method == OURS:
            ours_points = points
        elif method in PEER_METHODS:  # one more round of ours, between the peers' sweeps
            for pt in ours_points:
                pt.row["seconds_all"].append(pt.again())
            set_medians(ours_points)
        methods[method] = {"kind": kind, "rows": [pt.row for pt in points], "skipped": skipped}
    ratio, detail = speedups(methods)
    ratio_min, _ = speedups(methods, "seconds_min")
    compiled, compiled_detail = speedups(methods, peers=COMPILED_METHODS, label="compiled")
    switch_gain = {}
    for target in TARGETS:
        ours, explicit = (cost_at_error(methods[m]["rows"], target)[0] for m in (OURS, OURS_EXPLICIT))
        switch_gain[target_key(target)] = explicit / ours if ours and explicit else None
    return {
        "scene": scene.to_dict(), "fs_hz": sample_rate(scene), "n_samples": ref_info["n_samples"],
        "t_stop_s": ref_info["t_stop_s"], "stop_reason": ref_info["stop_reason"],
        "reference": ref_info, "methods": methods,
        "speedup_vs_scipy": ratio, "speedup_detail": detail, "speedup_vs_scipy_min_times": ratio_min,
        "speedup_vs_compiled": compiled, "speedup_vs_compiled_detail": compiled_detail,
        "speedup_vs_dop853_only": switch_gain,
    }
