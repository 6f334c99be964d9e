"""Command line: parse arguments, call one stage function, map errors to exit codes.

Exit codes: 0 success (also when the motion ends early for a named reason, which
``run.json`` records), 2 bad input (one line on stderr naming the field and the fix), 130
interrupted (Ctrl-C), 143 terminated (SIGTERM); either leaves the unfinished stage unwritten.
"""
import argparse
import contextlib
import math
import multiprocessing
import os
import signal
import sys
import warnings
from pathlib import Path

from . import _numba_cache
from .io import check_target, read_json
from .scene import SceneError, load_scene, scene_names
from . import stages
from .stages import listen as listening
from .stages.common import (
    AUDIO, RUN, SUMMARY, OutputError, analysis_digest, intact, recorded_digest, render_digest, simulation_digest,
)

DEFAULT_PARAMS = "params.yaml"


class Progress:
    """Progress of a long stage on stderr: a live line on a terminal, tenths otherwise.

    Called as ``progress(done, total)``: simulated seconds (``t, t_end``) or, with
    ``fraction=True``, steps of work.
    """

    def __init__(self, label, stream=sys.stderr, *, fraction=False):
        self.label, self.stream, self.shown, self.fraction = label, stream, -1, fraction
        self.live = stream.isatty()

    def __call__(self, done, total):
        tenth = int(10 * done / total) if total > 0 else 10
        if self.live:
            shown = f"{100 * done / total:.0f}%" if self.fraction else f"t = {done:.3f} / {total:g} s"
            self.stream.write(f"\r{self.label}: {shown}")
            self.stream.flush()
        elif tenth > self.shown:
            self.stream.write(f"{self.label}: {10 * tenth}%\n")
        self.shown = tenth

    def close(self):
        if self.live:
            self.stream.write("\n")


def _simulate_one(scene, out_dir, *, fs, quiet, force=True):
    """Simulate one scene unless its outputs are up to date; return its output folder."""
    out_dir = Path(out_dir or Path("data") / scene.name)
    if not force and _simulated(out_dir, scene, fs):
        print(f"{scene.name}: simulate up to date in {out_dir}", file=sys.stderr)
        return out_dir
    progress = None if quiet else Progress(f"simulate {scene.name}")
    record = stages.run_simulate(scene, out_dir, fs=fs, progress=progress)
    if progress is not None:
        progress.close()
    solver, checks, model = record["solver"], record["checks"], record["model"]
    chosen = f"model auto -> {model['used']}, " if model["requested"] == "auto" else ""
    print(f"{scene.name}: {chosen}{record['stop_reason']} at t = {record['t_stop_s']:.6g} s, "
          f"{record['n_samples']} samples at {record['fs_hz']:g} Hz, {solver['steps']} steps, "
          f"run {solver['run_s']:.3f} s (compile/load {solver['compile_s']:.2f} s), "
          f"energy budget {checks['energy_budget_error']:.1e}, rolling residual {checks['rolling_residual']:.1e} "
          f"-> {out_dir}")
    return out_dir


# Whether a stage's outputs in a run folder are up to date for ``scene``: its completion mark
# records the digest of the same inputs, and every file the mark vouches for is intact.

def _simulated(run_dir, scene, fs=None):
    return recorded_digest(run_dir / RUN) == simulation_digest(scene, fs) and intact(run_dir, read_json(run_dir / RUN))


def _analyzed(run_dir, scene):
    record = read_json(run_dir / RUN)
    return (isinstance(record, dict) and recorded_digest(run_dir / SUMMARY) == analysis_digest(scene, record)
            and intact(run_dir, read_json(run_dir / SUMMARY)))


def _rendered(run_dir, scene):
    summary = read_json(run_dir / SUMMARY)
    return (isinstance(summary, dict) and recorded_digest(run_dir / AUDIO) == render_digest(scene, summary)
            and intact(run_dir, read_json(run_dir / AUDIO)))


def _reported(run_dir, report_dir):
    from .stages.report import figure_plan, stale_figures

    return not stale_figures(report_dir, figure_plan(run_dir))


def _analyze_one(run_dir, *, scene=None, force=True):
    """Analyze one simulate output unless analysis.json records the same inputs."""
    run_dir = Path(run_dir)
    if not force and scene is not None and _analyzed(run_dir, scene):
        print(f"{run_dir.name}: analyze up to date in {run_dir}", file=sys.stderr)
        return
    summary = stages.run_analyze(run_dir, scene=scene)
    forced, natural = summary.get("forced", {}), summary.get("natural", {})
    skipped = summary.get("skipped", {})
    ran = [a for a in summary["analyses"] if a not in skipped]
    parts = [f"{run_dir.name}: analyzed {', '.join(ran) or 'nothing'}"
             + (f" (skipped: {', '.join(skipped)})" if skipped else "")]
    if forced.get("ratio_psidot_median") is not None:
        parts.append(f"forced/psi' = {forced['ratio_psidot_median']:.4f} "
                     f"(5-95 %: {forced['ratio_psidot_p5']:.4f}-{forced['ratio_psidot_p95']:.4f})")
    if natural.get("hz") is not None:
        parts.append(f"natural {natural['hz']:.4g} +- {natural['hz_err']:.2g} Hz")
    print(", ".join(parts) + f" -> {run_dir}")


def cmd_simulate(args):
    scene = load_scene(args.scene, params=args.params, overrides=args.set)
    _simulate_one(scene, args.output, fs=args.fs, quiet=args.quiet)


def _render_one(run_dir, *, scene=None, quiet=False, force=True):
    """Render one analyzed run unless audio.json records the same inputs."""
    run_dir = Path(run_dir)
    if not force and scene is not None and _rendered(run_dir, scene):
        print(f"{run_dir.name}: render up to date in {run_dir}", file=sys.stderr)
        return
    progress = None if quiet else Progress(f"render {run_dir.name}", fraction=True)
    audio = stages.run_render(run_dir, scene=scene, progress=progress)
    if progress is not None:
        progress.close()
    parts = []
    for entry in audio["files"]:
        note = f"{entry['path']} ({entry['kind']}, x{entry['factor']:g}, {entry['duration_s']:.3g} s"
        if entry.get("check"):
            note += f", pitch within {entry['check']['median_abs_cents']:.2g} cents of intended"
        parts.append(note + ")")
    skipped = "; ".join(f"{kind} skipped: {why}" for kind, why in audio.get("skipped", {}).items())
    print(f"{run_dir.name}: rendered " + (", ".join(parts) or "nothing") + (f" ({skipped})" if skipped else "")
          + f" -> {run_dir}")


def cmd_render(args):
    scene = load_scene(args.scene, params=args.params) if args.scene else None
    _render_one(args.dir, scene=scene, quiet=args.quiet)


def cmd_analyze(args):
    scene = load_scene(args.scene, params=args.params) if args.scene else None
    _analyze_one(args.dir, scene=scene)


def _print_comparison(result, where):
    forced, natural = result["forced_hz_ratio"], result["natural_hz_ratio"]
    print(f"{result['b']} vs {result['a']} (E x {result['E_ratio']:.3g}): forced frequency x "
          f"{_fmt(forced['median'])}, natural x {_fmt(natural['median'])}, forced amplitude x "
          f"{_fmt(result['forced_amplitude_ratio'])} -> {where}")


def _fmt(x):
    return "n/a" if x is None else f"{x:.4f}"


def cmd_compare(args):
    a, b = Path(args.dir_a), Path(args.dir_b)
    out_file = Path(args.output or Path("reports") / "compare" / f"{b.name}_vs_{a.name}.json")
    check_target(out_file)  # before any work: -o naming a folder or a device is refused at once
    _print_comparison(stages.run_compare(a, b, out_file), out_file)


def _report_one(name, *, data, reports, force=False):
    """Draw the figures of one scene's report whose inputs changed (all with ``force``)."""
    result = stages.run_report(Path(data) / name, Path(reports) / name, force=force)
    drawn, kept = result["drawn"], result["kept"]
    if drawn:
        counted = f"{len(drawn)} figure{'s' if len(drawn) > 1 else ''}" + (f" ({len(kept)} up to date)" if kept else "")
        print(f"{name}: drew {counted} -> {reports}/{name}")
    else:
        print(f"{name}: report up to date in {reports}/{name}", file=sys.stderr)


def _index(names, *, data, reports, force=False):
    page, comparisons = stages.run_index(names, data_dir=data, reports_dir=reports, force=force)
    if comparisons is None:
        print(f"index up to date in {page}", file=sys.stderr)
        return
    for result in comparisons:
        _print_comparison(result, Path(reports) / "compare")
    print(f"index -> {page}")


def cmd_report(args):
    names = args.scenes or scene_names(args.params)
    if not args.index_only:
        for name in names:
            _report_one(name, data=args.data, reports=args.output)
    if not args.no_index:
        _index(names, data=args.data, reports=args.output)


def _print_progress(message):
    print(message, file=sys.stderr)


def cmd_bench(args):
    from .studies.bench import run_bench

    out = _study_output(args)
    run_bench(out_dir=out, quick=args.quick, repeats=args.repeats, progress=_print_progress)
    print(f"work-precision benchmark -> {out / 'work_precision.json'}")


def cmd_stress(args):
    from .studies.stress import run_stress

    out = _study_output(args)
    summary = run_stress(out_dir=out, quick=args.quick, n_fuzz=args.fuzz, seed=args.seed, progress=_print_progress)
    fuzz = summary["fuzz"]
    print(f"stress: {fuzz['scenes']} fuzz scenes, {fuzz['finished']} finished, stopped {fuzz['stopped']}, "
          f"{fuzz['crashes']} crashes, {fuzz['nonfinite']} non-finite -> {out / 'summary.json'}")


def cmd_docs(args):
    changed = stages.run_docs(".", check=args.check)
    names = ", ".join(str(path) for path in changed)
    if args.check and changed:
        print(f"error: {names} disagree with reports/bench and reports/stress; run 'euler-disk docs'", file=sys.stderr)
        return 1
    print(f"docs: {'checked, up to date' if args.check else (f'wrote {names}' if changed else 'up to date')}")
    return 0


def cmd_listen(args):
    out = Path(args.output or Path("reports") / "listen" / Path(args.audio).stem)
    summary = stages.run_listen(args.audio, out, fmin_hz=args.fmin, fmax_hz=args.fmax, hop_s=args.hop)
    fit = summary["fit"]
    rise = (f"n = {fit['n']:.4g} +- {fit['n_err']:.2g}, t0 = {fit['t0']:.4g} +- {fit['t0_err']:.2g} s"
            if fit["n"] is not None else "no power-law fit")
    heard = "" if summary["settings"]["heard_in"] == "signal" else " (in its power's envelope: a rattle)"
    room = "" if not fit.get("room") else f" (corrected by {1e3 * fit['room']['delay_s']:.2g} ms for the room)"
    print(f"listen: whirr{heard} {summary['track']['f_start_hz']:.4g} -> {summary['track']['f_end_hz']:.4g} Hz, "
          f"ends at {summary['end_s']:.4g} s; {rise}{room} -> {out / 'listen.json'}")


def cmd_fit(args):
    from .studies.fit import run_fit

    scene = load_scene(args.scene, params=args.params)
    summary = run_fit(Path(args.dir), scene, args.free, observable=args.observable, factor=args.factor,
                      out_dir=Path(args.output) if args.output else None,
                      progress=None if args.quiet else _print_progress)
    values = ", ".join(f"{name} = {p['value']:.5g} +- {p['err']:.2g}" for name, p in summary["parameters"].items())
    if summary["verdict"] is not None:
        print(f"fit: {summary['verdict']}")
    print(f"fit: {values}; residual rms {summary['residual_rms_hz']:.3g} Hz over {summary['frames']} frames, "
          f"{summary['simulations']} simulations -> {Path(args.output or args.dir) / 'fit.json'}")


def cmd_sweep(args):
    from .studies.sweep import run_sweep

    cores = available_cores()
    if args.workers and args.workers > cores and not args.oversubscribe:
        raise SceneError("--workers", f"{args.workers} workers on {cores} cores would oversubscribe them",
                         f"give at most {cores}, or add --oversubscribe")
    out = Path(args.output or Path("reports") / "sweep" / Path(args.spec).stem)
    table = run_sweep(args.spec, out=out, scheduler=args.scheduler, workers=args.workers, progress=_print_progress)
    print(f"sweep: {len(table.rows)} scenes -> {out}")


def _scene_pipeline(scene, *, quiet, force):
    """Simulate, analyze, render and report one scene, skipping what is up to date."""
    out_dir = _simulate_one(scene, None, fs=None, quiet=quiet, force=force)
    _analyze_one(out_dir, scene=scene, force=force)
    _render_one(out_dir, scene=scene, quiet=quiet, force=force)
    _report_one(scene.name, data="data", reports="reports", force=force)


def _up_to_date(scene):
    """True when every stage of ``scene`` in data/ and reports/ is up to date (nothing to run)."""
    run_dir = Path("data") / scene.name
    return (_simulated(run_dir, scene) and _analyzed(run_dir, scene) and _rendered(run_dir, scene)
            and _reported(run_dir, Path("reports") / scene.name))


def _line_buffered():
    """A worker's output goes out line by line, as the stages finish (not when the worker exits)."""
    sys.stdout.reconfigure(line_buffering=True)
    sys.stderr.reconfigure(line_buffering=True)


def cmd_run(args):
    names = args.scenes or scene_names(args.params)
    scenes = [load_scene(name, params=args.params) for name in names]  # validate all before running any
    pending = []
    for scene in scenes:
        if args.force or not _up_to_date(scene):
            pending.append(scene)
        else:
            print(f"{scene.name}: up to date in data/{scene.name} and reports/{scene.name}", file=sys.stderr)
    jobs = min(args.jobs, len(pending))
    if jobs <= 1:
        for scene in pending:
            _scene_pipeline(scene, quiet=args.quiet, force=args.force)
    else:
        # Each worker runs whole scenes; the stages' own lines are the progress (no live bars).
        # The longest simulated scenes go first, so that no worker is left alone with one at the end.
        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
        with context.Pool(jobs, initializer=_line_buffered) as pool:  # leaving it terminates the workers
            options = dict(quiet=True, force=args.force)
            for result in [pool.apply_async(_scene_pipeline, (scene,), options)
                           for scene in sorted(pending, key=lambda scene: scene.t_end, reverse=True)]:
                result.get()
    _index([scene.name for scene in scenes], data="data", reports="reports", force=args.force)


class Parser(argparse.ArgumentParser):
    """argparse with its errors on one line: ``error: <what>; see <prog> --help``, exit code 2."""

    def error(self, message):
        self.exit(2, f"error: {message}; see '{self.prog} --help'\n")


def available_cores():
    """The cores this process may run on (its CPU affinity where the system tells it)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def positive_number(unit):
    """argparse type of a finite number above zero, in ``unit``."""
    def parse(text):
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and value > 0):
            raise argparse.ArgumentTypeError(f"expected a number of {unit} above 0, got {text!r}")
        return value
    parse.__name__ = f"number of {unit}"
    return parse


positive_hz, positive_seconds = positive_number("Hz"), positive_number("s")


def whole_number(low):
    """argparse type of a count or seed: a whole number of at least ``low``."""
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < low:
            raise argparse.ArgumentTypeError(f"expected a whole number of at least {low}, got {text!r}")
        return value
    parse.__name__ = f"whole number >= {low}"
    return parse


def _params_option(parser):
    parser.add_argument("--params", default=DEFAULT_PARAMS, metavar="FILE",
                        help=f"file with the project's scenes (default: {DEFAULT_PARAMS})")


def _run_dir_options(parser, settings, *, made_by):
    """DIR, and --scene/--params to take ``settings`` from the params file instead of DIR/run.json."""
    parser.add_argument("dir", metavar="DIR", help=f"output folder of {made_by}")
    parser.add_argument("--scene", metavar="SCENE",
                        help=f"take {settings} from this scene instead of DIR/run.json; its simulation "
                             "settings must match the run's")
    _params_option(parser)


def _study_options(parser, folder):
    """-o/--output and --quick, shared by the bench and stress studies: the output goes to ``folder``,
    or with --quick to ``folder``-quick, so that a smoke test never overwrites the full study."""
    parser.add_argument("-o", "--output", metavar="DIR",
                        help=f"output folder (default: {folder}; {folder}-quick with --quick)")
    parser.add_argument("--quick", action="store_true", help="a short version, for a smoke test (bench: the paper's scene at "
                        "three tolerances, ours and the fastest peers, about a minute)")
    parser.set_defaults(study_folder=folder)


def _study_output(args):
    """The output folder of a bench or stress run (see :func:`_study_options`)."""
    return Path(args.output or (f"{args.study_folder}-quick" if args.quick else args.study_folder))


def _quiet_option(parser):
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress output")


def build_parser():
    parser = Parser(
        prog="euler-disk",
        description="Acoustic analysis pipeline for the deformable Euler disk (Villanueva & Epstein 2005).")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=Parser)

    sim = sub.add_parser("simulate", help="integrate one scene; write trajectory.npz and run.json",
                         description="Integrate one scene and write DIR/trajectory.npz and DIR/run.json.")
    sim.add_argument("scene", metavar="SCENE", help="a scene name in the params file, or a path to a scene YAML file")
    sim.add_argument("-o", "--output", metavar="DIR", help="output folder (default: data/<scene name>)")
    sim.add_argument("--fs", type=positive_hz, metavar="HZ",
                     help="output sample rate in Hz (default: 20 samples per period of the rolling bending mode, "
                          "or of the highest forced frequency where model auto runs quasistatic)")
    sim.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE",
                     help="override a scene value, e.g. --set disk.E=96.5e9 (repeatable)")
    _params_option(sim)
    _quiet_option(sim)
    sim.set_defaults(func=cmd_simulate)

    ana = sub.add_parser("analyze", help="measure forced and natural frequencies and contact diagnostics",
                         description="Read DIR/trajectory.npz and DIR/run.json; write DIR/analysis.json (summary) "
                                     "and DIR/analysis.npz (tracks).")
    _run_dir_options(ana, "the analysis settings (analysis, mu)", made_by="'euler-disk simulate'")
    ana.set_defaults(func=cmd_analyze)

    ren = sub.add_parser("render", help="render the disk's sound to WAV (physical, pitch, audification)",
                         description="Read DIR's trajectory and analysis; write DIR/audio/*.wav and "
                                     "DIR/audio.json (rates, durations, mappings, intended pitch, checks).")
    _run_dir_options(ren, "the audio settings", made_by="'euler-disk simulate' and 'analyze'")
    _quiet_option(ren)
    ren.set_defaults(func=cmd_render)

    cmp = sub.add_parser("compare", help="compare two analyzed runs that differ only in the material",
                         description="Forced and natural frequency ratios and amplitude ratios of DIR_B against "
                                     "DIR_A (two analyzed runs whose scenes differ only in E, rho, nu and t_end).")
    cmp.add_argument("dir_a", metavar="DIR_A", help="analyzed run folder (reference)")
    cmp.add_argument("dir_b", metavar="DIR_B", help="analyzed run folder (other material)")
    cmp.add_argument("-o", "--output", metavar="FILE",
                     help="output JSON (default: reports/compare/<DIR_B name>_vs_<DIR_A name>.json)")
    cmp.set_defaults(func=cmd_compare)

    rep = sub.add_parser("report", help="draw each scene's figures and write reports/index.html, where inputs changed",
                         description="Draw the paper's figures, spectrograms, ratio, contact and energy plots of "
                                     "each scene into OUT/<scene>/, compare the scenes that differ only in the "
                                     "material into OUT/compare/, and write OUT/index.html; a figure or the index "
                                     "whose inputs are unchanged (OUT/<scene>/figures.json, OUT/index.json) is "
                                     "left as it is.")
    rep.add_argument("scenes", nargs="*", metavar="SCENE", help="scene names (default: all in the params file)")
    _params_option(rep)
    rep.add_argument("--data", default="data", metavar="DIR", help="where the runs are (default: data)")
    rep.add_argument("-o", "--output", default="reports", metavar="DIR", help="report folder (default: reports)")
    only = rep.add_mutually_exclusive_group()
    only.add_argument("--index-only", action="store_true", help="only write OUT/index.html")
    only.add_argument("--no-index", action="store_true", help="only draw the scenes' figures")
    rep.set_defaults(func=cmd_report)

    ben = sub.add_parser("bench", help="work-precision benchmark against scipy and compiled peers on the same RHS",
                         description="Tolerance sweeps of the project's integrator, of scipy's solve_ivp "
                                     "(RK45, DOP853, Radau, LSODA) and, where numbalsoda is installed (the bench "
                                     "extra), of its compiled LSODA and DOP853, on the same compiled right-hand "
                                     "side, against a tight reference; writes OUT/work_precision.json and .png "
                                     "(about 10 minutes on 2 cores; --quick about one).")
    _study_options(ben, "reports/bench")
    ben.add_argument("--repeats", type=whole_number(1), default=5, metavar="N", help="timed runs per point (default 5)")
    ben.set_defaults(func=cmd_bench)

    stress = sub.add_parser("stress", help="stability study: friction law, tolerance, long runs, stiffness, fuzz",
                            description="Friction-law and tolerance convergence, a 100 s conservative run, the end "
                                        "of the paper's motions, stiffness across fidelity levels and a fuzz of "
                                        "random scenes; writes OUT/summary.json, plots and OUT/index.html (minutes).")
    _study_options(stress, "reports/stress")
    stress.add_argument("--fuzz", type=whole_number(0), default=200, metavar="N", help="random scenes (default 200)")
    stress.add_argument("--seed", type=whole_number(0), default=0, metavar="S", help="seed of the fuzz (default 0)")
    stress.set_defaults(func=cmd_stress)

    docs = sub.add_parser("docs", help="write docs/benchmarks.md and the README's headline from reports/",
                          description="Generate docs/benchmarks.md and the README's headline table from the "
                                      "tracked study results (reports/bench/work_precision.json, "
                                      "reports/stress/summary.json); run it from the project folder.")
    docs.add_argument("--check", action="store_true",
                      help="write nothing; exit 1 when the committed files disagree with the results")
    docs.set_defaults(func=cmd_docs)

    lis = sub.add_parser("listen", help="the rising pitch of a recording: track, end, finite-time fit, report page",
                         description="Track the fundamental of a spinning disk's whirr in AUDIO (any file soundfile "
                                     "reads: WAV, FLAC, OGG; mono or multichannel, any rate), or of its power's "
                                     "envelope where the disk is heard as a rattle, find where the tone ends and fit "
                                     "f = A (t0 - t)^-n with its local exponent, t0 corrected for the room's delay; "
                                     "write DIR/listen.json, "
                                     "DIR/listen.npz, DIR/tracks.csv, figures and DIR/listen.html.")
    lis.add_argument("audio", metavar="AUDIO", help="the recording")
    lis.add_argument("-o", "--output", metavar="DIR", help="output folder (default: reports/listen/<AUDIO name>)")
    lis.add_argument("--fmin", type=positive_hz, default=listening.FMIN_HZ, metavar="HZ",
                     help=f"lowest fundamental searched, Hz (default {listening.FMIN_HZ:g})")
    lis.add_argument("--fmax", type=positive_hz, default=listening.FMAX_HZ, metavar="HZ",
                     help=f"highest fundamental searched, Hz (default {listening.FMAX_HZ:g})")
    lis.add_argument("--hop", type=positive_seconds, default=listening.HOP_S, metavar="S",
                     help=f"spacing of the track's frames, s (default {listening.HOP_S:g})")
    lis.set_defaults(func=cmd_listen)

    fit = sub.add_parser("fit", help="fit scene values to a recording's track (after 'listen')",
                         description="Fit the named scene values (and, with offset_s among them, the clock offset) "
                                     "so that the model's frequency (the observable, times --factor) follows the "
                                     "track of 'euler-disk listen' in DIR, by least squares over the simulator; "
                                     "write fit.json (values, 1-sigma, correlation, residual), fit.npz, fit.png and "
                                     "fit.html. With several --free, each hypothesis is fitted and ranked by the "
                                     "Bayesian information criterion on the track's independent frames; the "
                                     "preferred one is written, with the table of all and the verdict.")
    fit.add_argument("dir", metavar="DIR", help="output folder of 'euler-disk listen'")
    fit.add_argument("--scene", required=True, metavar="SCENE", help="scene name or YAML file that starts the fit")
    fit.add_argument("--free", required=True, action="append", metavar="KEY.PATH[,KEY.PATH...]",
                     help="scene values to fit, e.g. dissipation.d[1],initial.theta_deg (add offset_s to fit the "
                          "clock offset too; default: the scene starts at the track's first frame); KEY.PATH=VALUE "
                          "holds a value for this fit only; repeat --free to compare hypotheses (which dissipation "
                          "explains the track), ranked by the information criterion")
    fit.add_argument("--observable", default="precession", choices=("precession", "contact", "wobble"),
                     help="the motion's frequency the sound follows: precession |phi'|/2pi (default), contact "
                          "|psi'|/2pi, wobble (the steady motion's wobble: the line a pitch render plays)")
    fit.add_argument("--factor", type=positive_number("times"), default=1.0, metavar="F",
                     help="the recording's frequencies over the motion's (1 for a disk; a pitch render's factor)")
    fit.add_argument("-o", "--output", metavar="OUT", help="output folder (default: DIR)")
    _params_option(fit)
    _quiet_option(fit)
    fit.set_defaults(func=cmd_fit)

    sweep = sub.add_parser("sweep", help="a grid or random sweep of scenes, in parallel (local or Dask)",
                           description="Simulate and analyze every scene of SPEC (a YAML grid or random sweep "
                                       "around a base scene) in parallel and gather one table (CSV, JSON, PNG).")
    sweep.add_argument("spec", metavar="SPEC", help="sweep specification (YAML)")
    sweep.add_argument("-o", "--output", metavar="DIR", help="output folder (default: reports/sweep/<SPEC name>)")
    sweep.add_argument("--scheduler", metavar="ADDRESS",
                       help="a Dask scheduler, e.g. tcp://127.0.0.1:8786 (default: local processes)")
    sweep.add_argument("--workers", type=whole_number(1), metavar="N", help="local worker processes (default: cores)")
    sweep.add_argument("--oversubscribe", action="store_true", help="allow more --workers than cores")
    sweep.set_defaults(func=cmd_sweep)

    run = sub.add_parser("run", help="the whole pipeline on scenes of the params file, skipping up-to-date stages",
                         description="Simulate, analyze, render and report each scene (default: all in the params "
                                     "file) into data/<scene>/ and reports/<scene>/, several scenes at once (-j), "
                                     "skipping every stage and figure whose inputs are unchanged, then write the "
                                     "index (reports/index.html), comparing scenes that differ only in the material.")
    run.add_argument("scenes", nargs="*", metavar="SCENE", help="scene names (default: all)")
    _params_option(run)
    run.add_argument("--force", action="store_true", help="rerun every stage even when up to date")
    run.add_argument("-j", "--jobs", type=whole_number(1), default=available_cores(), metavar="N",
                     help=f"scenes run at once, in worker processes (default: the cores, here {available_cores()})")
    _quiet_option(run)
    run.set_defaults(func=cmd_run)
    return parser


class Terminated(BaseException):
    """SIGTERM, raised where the process is (between compiled chunks at the latest), so that the
    unfinished stage unwinds as it does on Ctrl-C: its temporary files removed, nothing written."""


def _terminate(signum, frame):
    raise Terminated


@contextlib.contextmanager
def _sigterm_unwinds():
    """SIGTERM raises :class:`Terminated` within the block (in the main thread; elsewhere as before)."""
    try:
        previous = signal.signal(signal.SIGTERM, _terminate)
    except ValueError:  # not the main thread: signals are not ours to take
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def main(argv=None):
    args = build_parser().parse_args(argv)
    _numba_cache.prune(_numba_cache.cache_root())  # kernels' cache folders beyond the most recently used
    with warnings.catch_warnings(), _sigterm_unwinds():
        warnings.simplefilter("always")
        shown = set()  # a scene is validated again at every stage: each warning is said once

        def show(message, *_, **__):
            if str(message) not in shown:
                shown.add(str(message))
                print(f"warning: {message}", file=sys.stderr)

        warnings.showwarning = show
        try:
            code = args.func(args)
        except (SceneError, OutputError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("error: interrupted; outputs of the unfinished stage were not written", file=sys.stderr)
            return 130
        except Terminated:
            print("error: terminated; outputs of the unfinished stage were not written", file=sys.stderr)
            return 128 + signal.SIGTERM
    return code or 0
