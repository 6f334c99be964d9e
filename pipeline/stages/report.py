"""The report stage: one scene's figures into ``reports/<scene>/``.

The figures a scene gets are a pure function of its run folder (:func:`planned_figures`),
so the index page (:mod:`pipeline.stages.index`) can be written from ``data/`` alone and
links exactly what this stage draws.
"""
import hashlib
import json
import re
from pathlib import Path

import numpy as np

from ..io import folder_lock, read_json, write_json, write_png
from .common import (
    AUDIO, RUN, SUMMARY, TRACKS, code_digest, file_digest, load_run, package_version, prepare_output_dir, read_analysis,
    read_audio_record, vouch, vouched,
)


#: Samples a spectrogram needs (shorter runs get the time series only).
MIN_SPECTROGRAM_SAMPLES = 16
#: The report stage's completion mark in a scene's report folder: each figure's input digest
#: and the PNG's SHA-256, so that a rerun draws only the figures whose inputs changed.
FIGURES = "figures.json"
#: Resolution of the PNGs, dots per inch.
DPI = 90
#: The figures drawn from the trajectory alone (``run.json`` vouches for it); the others of
#: the run folder also read the analysis, and a WAV's spectrogram reads that WAV alone.
#: The names a figure of this stage has (a figures.json naming anything else is not followed).
FIGURE_FILE = re.compile(r"[a-zA-Z0-9_]+\.png")
TRAJECTORY_FIGURES = ("w1.png", "psidot_k.png", "friction.png", "normal.png", "path.png", "energy.png")
#: The trajectory's signals each figure reads besides ``t`` (a figure whose signals the run did not
#: store, ``solver.store``, is not drawn); the figures not named here read the analysis alone.
FIGURE_READS = {
    "w1.png": ("w1",), "psidot_k.png": ("psidot",), "friction.png": ("Fx", "Fy"), "normal.png": ("Fz",),
    "path.png": ("x1", "y1", "phi", "theta"), "energy.png": ("energy", "dissipated"),
    "spectrogram_w1.png": ("w1", "psidot"), "spectrogram_Fz.png": ("Fz", "psidot"),
    "natural.png": ("w1", "thetadot"), "contact.png": ("Fz",),
}


def planned_figures(run_dir):
    """``[(file name, caption), ...]`` the report of ``run_dir`` draws, in page order."""
    run_dir = Path(run_dir)
    plan = [
        ("w1.png", "w1/R vs t (the paper's Figs. 3, 8, 10, 11)"),
        ("psidot_k.png", "psi'/k vs t (Fig. 4)"),
        ("friction.png", "friction magnitude |F_t|/(E R c) vs t (Fig. 5)"),
        ("normal.png", "normal force Fz/(E R c) vs t (Fig. 6)"),
        ("path.png", "x-y path of the contact point P (Fig. 7)"),
        ("energy.png", "energy budget: E, W and the closure error"),
    ]
    summary = read_json(run_dir / SUMMARY) if (run_dir / TRACKS).exists() else None
    record = read_json(run_dir / RUN) or {}
    if summary is not None and record.get("n_samples", 0) >= MIN_SPECTROGRAM_SAMPLES:
        plan += [
            ("spectrogram_w1.png", "spectrogram of w1 with |psi'|/2pi, the forced and the natural tracks"),
            ("spectrogram_Fz.png", "spectrogram of Fz with the same tracks"),
        ]
        if "forced" in summary:
            plan.append(("ratio.png", "forced frequency over |psi'|/2pi, |phi'|/2pi and the predicted wobble"))
            plan.append(("ratio_theta.png", "forced frequency over |psi'|/2pi and |phi'|/2pi against theta, with "
                                            "the rigid disk's nutation sqrt((3 + sin^2 theta)/5) drawn over them"))
        if ((summary.get("rise_fit") or {}).get("local_exponent") or {}).get("n"):
            plan.append(("rise.png", "the forced frequency against t0 - t on log axes, its finite-time fit, and the "
                                     "local exponent"))
        if ((summary.get("rise_fit_theta") or {}).get("local_exponent") or {}).get("n"):
            plan.append(("exponents.png", "the local exponents of theta and phi' against t0 - t, with each "
                                          "dissipation law's asymptote"))
        if "stick_fraction" in (summary.get("natural") or {}):
            plan.append(("natural.png", "the bending mode's instantaneous frequency, stick phases shaded, with its "
                                        "predictions and the rim-held, rolling and free references"))
        if "contact" in summary:
            plan.append(("contact.png", "friction needed for rolling against mu, slip onset, normal force"))
        for member in summary.get("modes", [])[1:]:  # the plate model's members beyond w1 (drawn above)
            n, s_ = member["mode"]
            plan.append((f"member_{member['name']}.png", f"spectrogram of the ({n},{s_}) {member['member']} member "
                                                         f"{member['name']} with {n}|psi'|/2pi and its measured lines"))
    audio = read_audio_record(run_dir) or {}
    for entry in audio.get("files", []):
        stem = Path(entry["path"]).stem
        plan.append((f"spectrogram_{stem}.png", f"spectrogram of {entry['path']} ({entry['kind']})"))
    stored = record.get("stored")
    if stored is None:  # a run.json that does not say (written by hand): every signal is there
        return plan
    return [(name, caption) for name, caption in plan if all(signal in stored for signal in figure_reads(name))]


def figure_reads(name):
    """The trajectory's signals figure ``name`` reads besides ``t`` (:data:`FIGURE_READS`; a plate
    member's spectrogram, ``member_<signal>.png``, reads its member and psi')."""
    if name.startswith("member_"):
        return (name[len("member_"):-len(".png")], "psidot")
    return FIGURE_READS.get(name, ())


def _draw(name, s, record, tracks, summary, run_dir):
    """The figure called ``name`` (see :func:`planned_figures`)."""
    # Imported when a figure is drawn: a report that is up to date loads no plotting or DSP.
    from ..analysis.frequencies import rigid_nutation_ratio
    from ..analysis.natural import instantaneous_frequency, stick_mask
    from ..physics.kinematics import contact_path
    from ..report import figures

    scene = record["scene"]
    disk = scene["disk"]
    t = s["t"]
    erc = disk["E"] * disk["R"] * disk["c"]
    k = np.sqrt(disk["E"] * disk["nu"] / (disk["rho"] * disk["c"] * disk["R"])) if disk["nu"] > 0 else np.nan
    label = record["scene"].get("name", Path(run_dir).name)
    if name == "w1.png":
        return figures.time_series(t, s["w1"] / disk["R"], title=f"{label}: w1/R", ylabel="w1 / R")
    if name == "psidot_k.png":
        return figures.time_series(t, s["psidot"] / k, title=f"{label}: psi'/k (k = {k:.5g} 1/s)", ylabel="psi' / k")
    if name == "friction.png":
        return figures.time_series(t, np.hypot(s["Fx"], s["Fy"]) / erc, title=f"{label}: friction magnitude",
                                   ylabel="|F_t| / (E R c)")
    if name == "normal.png":
        return figures.time_series(t, s["Fz"] / erc, title=f"{label}: normal force", ylabel="Fz / (E R c)")
    if name == "path.png":
        return figures.contact_path(*contact_path(s["x1"], s["y1"], s["phi"], s["theta"], disk["R"]),
                                    title=f"{label}: path of P")
    if name == "energy.png":
        return figures.energy_budget(t, s["energy"], s["dissipated"])
    psidot_hz = np.abs(s["psidot"]) / (2 * np.pi)
    overlays = [(t, psidot_hz, "|psi'|/2pi", "r-")]
    if tracks is not None:
        overlays += [(tracks["t"], tracks["f_forced"], "forced (measured)", "w.")] if "f_forced" in tracks else []
        overlays += [(tracks["t"], tracks["f_natural"], "natural (measured)", "c.")] if "f_natural" in tracks else []
    natural = (summary or {}).get("natural", {}).get("hz") or 0.0
    fs = record["fs_hz"]
    zoom = 1.5 * float(np.max(psidot_hz, initial=1.0))
    fmax = min(fs / 2, max(1.5 * natural, 2 * zoom))
    if name in ("spectrogram_w1.png", "spectrogram_Fz.png"):
        signal_name = name[len("spectrogram_"):-len(".png")]
        return figures.spectrogram(s[signal_name], fs, title=f"{label}: {signal_name}", fmax=fmax,
                                   overlays=overlays, zoom_hz=zoom)
    if name.startswith("member_"):
        member = next(m for m in summary["modes"] if f"member_{m['name']}.png" == name)
        n = member["mode"][0]
        lines = [(t, n * psidot_hz, f"{n}|psi'|/2pi", "r-")] + [  # the lines measured (a member's may be none)
            (tracks["t"], tracks[f"f_{member['name']}_{kind}"], f"{kind} (measured)", style)
            for kind, style in (("wobble", "w."), ("sweep", "c.")) if np.isfinite(tracks.get(f"f_{member['name']}_{kind}", np.nan)).any()]
        top = max(1.5 * (member["natural_hz"] or member["free_hz"]), 2 * n * zoom)
        return figures.spectrogram(s[member["name"]], fs, title=f"{label}: {member['name']}", fmax=min(fs / 2, top),
                                   overlays=lines, zoom_hz=max(n, 1) * zoom)
    if name == "ratio.png":
        pairs = [("forced / (|psi'|/2pi)", tracks["f_forced"] / tracks["psidot_hz"]),
                 ("forced / (|phi'|/2pi)", tracks["f_forced"] / tracks["phidot_hz"]),
                 ("forced / predicted wobble", tracks["f_forced"] / tracks["f_wobble_pred"])]
        return figures.ratio_track(tracks["t"], pairs, title=f"{label}: frequency ratios")
    if name == "ratio_theta.png":
        theta_deg = np.degrees(tracks["theta_mean"])
        f, err = tracks["f_forced"], tracks["f_forced_err"]
        curve = np.linspace(max(float(np.nanmin(theta_deg)), 0.1), float(np.nanmax(theta_deg)), 200)
        nutation = rigid_nutation_ratio(np.radians(curve))
        return figures.ratio_against_theta(
            theta_deg, [("forced / (|psi'|/2pi)", f / tracks["psidot_hz"], err / tracks["psidot_hz"]),
                        ("forced / (|phi'|/2pi)", f / tracks["phidot_hz"], err / tracks["phidot_hz"]),
                        ("forced / predicted wobble", f / tracks["f_wobble_pred"], err / tracks["f_wobble_pred"])],
            nutation=[("rigid nutation / |psi'| (b = 0)", curve, nutation / np.cos(np.radians(curve))),
                      ("rigid nutation / |phi'|", curve, nutation)],
            title=f"{label}: forced frequency against theta")
    if name == "rise.png":
        return figures.rise_on_log_axes(tracks["t"], tracks["f_forced"], tracks["f_forced_err"], summary["rise_fit"],
                                        title=f"{label}: the finite-time rise of the forced frequency")
    if name == "exponents.png":
        return figures.motion_exponents(summary["rise_fit_theta"], summary.get("rise_fit_phidot"),
                                        title=f"{label}: how theta and the precession approach t0")
    if name == "natural.png":
        natural = summary["natural"]
        stick = stick_mask(s["thetadot"], sign_law=scene["friction"]["sign"], width=scene["friction"]["width"],
                           d1=scene["dissipation"]["d"][0])
        traces = []
        for phase, where, centre in (("slipping", ~stick, natural["slip_predicted_hz"] or natural["rolling_hz"]),
                                     ("stuck", stick, natural["stick_predicted_hz"])):
            if centre is not None and where.any():
                hz, *_ = instantaneous_frequency(t, s["w1"], fs, centre, where)
                traces.append((f"{phase}: band-passed around {centre:.4g} Hz", hz))
        return figures.natural_phases(
            t, traces, stick,
            references=[("rim held", natural["rim_held_hz"]), ("predicted, theta held", natural["stick_predicted_hz"]),
                        ("rolling (stiff limit)", natural["rolling_hz"]),
                        ("predicted, theta' free", natural["slip_predicted_hz"]), ("free", natural["free_hz"])],
            title=f"{label}: bending mode; measured {_pm_text(natural, 'hz')} (whole run),\n"
                  f"{_pm_text(natural, 'slip_hz')} (slipping), {_pm_text(natural, 'stick_hz')} (stuck)")
    if name == "contact.png":
        contact = summary["contact"]
        return figures.contact_diagnostics(tracks["contact_t"], tracks["friction_ratio"], t, s["Fz"], mu=scene["mu"],
                                           slip_onset=contact["slip_onset_s"], liftoff_s=contact["liftoff_s"],
                                           min_normal=(contact["min_normal_t"], contact["min_normal_N"]),
                                           sliding=contact.get("sliding"))
    return _wav_spectrogram(name, run_dir)


def _pm_text(block, key):
    value, err = block.get(key), block.get(f"{key}_err")
    return "unmeasured" if value is None else f"{value:.4g} +- {err:.2g} Hz"


def _wav_spectrogram(name, run_dir):
    import soundfile

    from ..report import figures

    audio = read_audio_record(run_dir) or {}
    entry = next(e for e in audio.get("files", []) if f"spectrogram_{Path(e['path']).stem}.png" == name)
    x, rate = soundfile.read(Path(run_dir) / entry["path"], always_2d=True)
    overlays = []
    if entry.get("intended_t") is not None:
        overlays.append((np.asarray(entry["intended_t"]), np.asarray(entry["intended_hz"]), "intended fundamental",
                         "c-"))
    return figures.spectrogram(x[:, 0], rate, title=f"{entry['path']} ({entry['kind']}, factor {entry['factor']:g})",
                               fmax=min(rate / 2, 4000.0), overlays=overlays, window_s=0.05)


def figure_inputs(run_dir, name):
    """Digest of what figure ``name`` of ``run_dir`` is drawn from: the report's code, and
    ``run.json`` (which vouches for the trajectory), ``analysis.json`` (for the tracks) or the
    WAV's entry in ``audio.json`` (with its SHA-256), as the figure reads them."""
    run_dir = Path(run_dir)
    if name.startswith("spectrogram_") and name[len("spectrogram_"):-len(".png")] not in ("w1", "Fz"):
        audio = read_json(run_dir / AUDIO) or {}
        inputs = [entry for entry in audio.get("files", [])
                  if f"spectrogram_{Path(entry['path']).stem}.png" == name]
    else:
        marks = (RUN,) if name in TRAJECTORY_FIGURES else (RUN, SUMMARY)
        inputs = [file_digest(run_dir / mark) for mark in marks]
    blob = json.dumps({"figure": name, "inputs": inputs, "dpi": DPI, "version": package_version(),
                       "source": code_digest("report")}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()


def figure_plan(run_dir):
    """``{file name: input digest}`` (:func:`figure_inputs`) of every figure of
    :func:`planned_figures`, in page order."""
    return {name: figure_inputs(run_dir, name) for name, _ in planned_figures(run_dir)}


def stale_figures(out_dir, plan):
    """The figures of ``plan`` (:func:`figure_plan`) that ``out_dir`` does not hold as drawn from
    those inputs, by its ``figures.json``: missing, drawn from other inputs, or edited since."""
    out_dir = Path(out_dir)
    record = read_json(out_dir / FIGURES)
    drawn = vouched(record) or {}

    def current(name):
        try:
            return record["inputs"][name] == plan[name] and file_digest(out_dir / name) == drawn[name]
        except (KeyError, TypeError, OSError):
            return False

    return [name for name in plan if not current(name)]


def run_report(run_dir, out_dir, *, force=False):
    """Draw the figures of :func:`planned_figures` for ``run_dir`` into ``out_dir`` whose
    inputs (:func:`figure_inputs`) changed since ``out_dir/figures.json`` was written.

    Parameters
    ----------
    run_dir : path-like
        A simulated (and, for the spectral figures, analyzed) run folder.
    out_dir : path-like
        The scene's report folder, e.g. ``reports/<scene>``.
    force : bool, keyword-only
        Draw every figure, up to date or not.

    Returns
    -------
    dict
        ``drawn`` and ``kept``: the figures drawn now and those already up to date (file names,
        in page order). A figure the plan no longer holds is removed.
    """
    run_dir = Path(run_dir)
    s, record = load_run(run_dir)
    tracks = summary = None
    if (run_dir / TRACKS).exists():
        summary, tracks = read_analysis(run_dir, record)
    read_audio_record(run_dir)  # the WAVs checked against audio.json before any is drawn
    out_dir = prepare_output_dir(out_dir)
    with folder_lock(out_dir):
        plan = figure_plan(run_dir)
        drawn = list(plan) if force else stale_figures(out_dir, plan)
        for name in drawn:
            write_png(_draw(name, s, record, tracks, summary, run_dir), out_dir / name, dpi=DPI)
        before = vouched(read_json(out_dir / FIGURES)) or {}
        for name in set(before) - set(plan):  # figures this stage drew before, no longer planned
            if FIGURE_FILE.fullmatch(name):
                (out_dir / name).unlink(missing_ok=True)
        write_json(out_dir / FIGURES, vouch({"inputs": plan}, out_dir, *plan))
    return {"drawn": drawn, "kept": [name for name in plan if name not in drawn]}
