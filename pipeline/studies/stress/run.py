"""The stress study's entry point: :func:`run_stress` runs the sections and writes their results."""
import time
from pathlib import Path

from ...io import write_json
from ...simulation import simulate
from ...report.stress_page import write_index
from .end_of_motion import end_of_motion_section
from .friction_law import friction_law_section
from .fuzz import fuzz_section
from .hostile import hostile_section
from .long_run import long_run_section
from .plots import plot_end_of_motion, plot_friction, plot_fuzz, plot_long_run, plot_stiffness, plot_tolerance
from .scenes import variant_scene, say_to
from .stiffness import stiffness_section
from .tolerance import tolerance_section


def run_stress(*, out_dir="reports/stress", quick=False, n_fuzz=200, seed=0, progress=None):
    """Run every stress section; write ``summary.json``, the PNGs and ``index.html`` into ``out_dir``.

    Parameters
    ----------
    out_dir : str or Path
        Output folder, created if missing.
    quick : bool
        A tiny version of every section (few widths, 2 tolerances, 5 s long run, 3 fuzz
        scenes, 2 stiffness values, 5 hostile cases), for tests.
    n_fuzz : int
        Fuzz scenes (3 with ``quick``).
    seed : int
        Seed of the fuzz draws; scene i is reproducible from (seed, i) by :func:`fuzz_scene`.
    progress : callable, optional
        Called with one line of text per step.

    Returns
    -------
    dict
        The summary (as written to ``summary.json``).
    """
    say = say_to(progress)
    started = time.perf_counter()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if quick:
        n_fuzz = min(n_fuzz, 3)

    warm = simulate(variant_scene(t_end=0.01))
    say(f"kernel ready in {warm.stats['compile_s']:.1f} s")
    timings = {}

    def timed(name, fn, *args, **kwargs):
        tick = time.perf_counter()
        result = fn(*args, **kwargs)
        timings[name] = time.perf_counter() - tick
        return result

    friction = timed("friction_law", friction_law_section, quick=quick, progress=progress)
    tolerance = timed("tolerance", tolerance_section, quick=quick, progress=progress)
    long_run = timed("long_run", long_run_section, quick=quick, progress=progress)
    eom = timed("end_of_motion", end_of_motion_section, quick=quick, progress=progress)
    stiffness = timed("stiffness", stiffness_section, quick=quick, progress=progress)
    fuzz, records = timed("fuzz", fuzz_section, n=n_fuzz, seed=seed, progress=progress)
    hostile = timed("hostile", hostile_section, quick=quick, progress=progress)

    curves = [r.pop("_curve") for r in eom["rows"]]
    summary = {
        "quick": bool(quick),
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "friction_law": friction["rows"],
        "friction_law_converged_width": friction["converged_width"],
        "friction_law_settings": {"t_end": friction["t_end"], "signals": friction["signals"],
                                  "max_rel_change": "per signal max|a-b|/max|b| between this width (b) and the "
                                                    "previous, coarser one (a), over the common samples",
                                  "to_exact": "the same measure against the exact law (b)", "exact": friction["exact"]},
        "tolerance": tolerance["rows"],
        "tolerance_order": tolerance["order"],
        "tolerance_settings": {k: tolerance[k] for k in ("t_end", "friction_width", "reference", "signals",
                                                         "order_fit_rtols")},
        "long_run": long_run,
        "end_of_motion": eom,
        "stiffness": stiffness,
        "fuzz": fuzz,
        "hostile": hostile,
        "section_s": timings,
    }
    say("plots")
    for r, curve in zip(eom["rows"], curves):
        r["_curve"] = curve
    plot_friction(friction, out_dir / "friction_law.png")
    plot_tolerance(tolerance, out_dir / "tolerance.png")
    plot_long_run(long_run, out_dir / "long_run.png")
    plot_end_of_motion(eom, out_dir / "end_of_motion.png")
    plot_stiffness(stiffness, out_dir / "stiffness.png")
    plot_fuzz(fuzz, records, out_dir / "fuzz.png")
    for r in eom["rows"]:
        r.pop("_curve")
    summary["run_s"] = time.perf_counter() - started
    write_json(out_dir / "fuzz_scenes.json", records)
    write_index(summary, out_dir / "index.html")
    write_json(out_dir / "summary.json", summary)
    say(f"stress done in {summary['run_s']:.1f} s: fuzz {fuzz['finished']} finished, stopped {fuzz['stopped']}, "
        f"{fuzz['rejected']} rejected, {fuzz['crashes']} crashes, {fuzz['nonfinite']} non-finite")
    return summary
