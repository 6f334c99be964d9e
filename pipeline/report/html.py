"""The static report page: plain HTML that opens from disk, no external resources.

A small inline script checks, in the browser, that every image and audio file the page
links has loaded, and writes the result into ``#load-status`` (read by the browser test).
"""
from html import escape

STYLE = """
body { font-family: system-ui, sans-serif; margin: 2rem auto; max-width: 1000px; color: #222; }
h1 { font-size: 1.6rem; } h2 { border-bottom: 1px solid #ccc; padding-bottom: .2rem; margin-top: 2.5rem; }
table { border-collapse: collapse; margin: .8rem 0; font-size: .9rem; }
td, th { border: 1px solid #ccc; padding: .25rem .5rem; text-align: right; }
th { background: #f3f3f3; } td:first-child, th:first-child { text-align: left; }
figure { margin: 1rem 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: .85rem; color: #555; }
nav a { margin-right: 1rem; } .audio { margin: .5rem 0; } .note { color: #555; font-size: .9rem; }
table.claims td { text-align: left; vertical-align: top; } table.claims .why { color: #555; font-size: .85rem; }
table.claims ul { margin: 0; padding-left: 1rem; font-size: .8rem; }
td.verdict { font-weight: 600; white-space: nowrap; }
.v-holds { background: #d8f0d8; } .v-shape { background: #fbeec0; } .v-fails { background: #f6d0cc; }
.v-untestable { background: #e4e4e4; } .v-none { background: #fff; font-style: italic; }
"""

#: CSS class of each verdict of :mod:`pipeline.report.claims` (None: not measured).
VERDICT_CLASS = {"holds": "v-holds", "holds in shape, not in value": "v-shape", "does not hold": "v-fails",
                 "not testable in this model": "v-untestable", None: "v-none"}

LOAD_CHECK = """
<script>
window.addEventListener('load', function () {
  var images = Array.from(document.images);
  var audios = Array.from(document.querySelectorAll('audio'));
  var badImages = images.filter(function (im) { return !(im.complete && im.naturalWidth > 0); });
  var pending = audios.length, badAudio = [];
  function done() {
    var el = document.getElementById('load-status');
    var broken = badImages.map(function (im) { return im.getAttribute('src'); }).concat(badAudio);
    el.textContent = (broken.length ? 'broken: ' + broken.join(' ') : 'ok') +
      ' images=' + images.length + ' audio=' + audios.length;
    el.setAttribute('data-broken', String(broken.length));
  }
  if (!pending) { done(); return; }
  audios.forEach(function (a) {
    function settle(ok) { if (a._settled) return; a._settled = true;
      if (!ok) badAudio.push(a.getAttribute('src')); if (--pending === 0) done(); }
    if (a.readyState >= 1) settle(true);
    a.addEventListener('loadedmetadata', function () { settle(true); });
    a.addEventListener('error', function () { settle(false); });
    a.load();
  });
});
</script>
"""


def _fmt(value, digits=4):
    if value is None:
        return "&ndash;"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return escape(str(value))


def _metrics(section):
    run, analysis = section["run"], section["analysis"] or {}
    forced, natural, contact = analysis.get("forced", {}), analysis.get("natural", {}), analysis.get("contact", {})
    rise = analysis.get("rise_fit") or {}
    end = analysis.get("end_of_rolling") or {}
    theta_fit, phidot_fit = analysis.get("rise_fit_theta") or {}, analysis.get("rise_fit_phidot") or {}
    rows = [
        ("stop reason", run["stop_reason"], ""),
        ("stop time", run["t_stop_s"], "s"),
        ("run time (compiled)", run["solver"]["run_s"], "s"),
        ("steps / rejected", f"{run['solver']['steps']} / {run['solver']['rejected_steps']}", ""),
        ("energy-budget error", run["checks"]["energy_budget_error"], "relative"),
        ("rolling-constraint residual", run["checks"]["rolling_residual"], "relative"),
        ("forced / (|psi'|/2pi), median", forced.get("ratio_psidot_median"), ""),
        ("forced / (|psi'|/2pi), 5-95 %", _range(forced, "psidot"), ""),
        ("correlation with |psi'|", _fmt_digits(forced.get("correlation_psidot"), 6), ""),
        ("forced / predicted wobble (b = steady_b(theta, phi')), median", forced.get("ratio_wobble_pred_median"), ""),
        ("forced / predicted wobble at b = 0, median", forced.get("ratio_wobble_pred_b0_median"), ""),
        ("natural frequency, whole run", _pm(natural.get("hz"), natural.get("hz_err")), "Hz"),
        ("natural, theta' slipping: measured", _pm(natural.get("slip_hz"), natural.get("slip_hz_err")), "Hz"),
        ("natural, theta' slipping: predicted (linearized, theta' free)", natural.get("slip_predicted_hz"), "Hz"),
        ("natural, theta' stuck: measured", _pm(natural.get("stick_hz"), natural.get("stick_hz_err"))
         or natural.get("stick_reason"), "Hz"),
        ("natural, theta' stuck: predicted (linearized, theta held)", natural.get("stick_predicted_hz"), "Hz"),
        ("share of time theta' sticks", natural.get("stick_fraction"), ""),
        ("bending mode: rim held (m/3)", natural.get("rim_held_hz"), "Hz"),
        ("bending mode: rolling, stiff limit (2m/15)", natural.get("rolling_hz"), "Hz"),
        ("bending mode: floating free (m/12)", natural.get("free_hz"), "Hz"),
        ("lift-off", contact.get("liftoff_s"), "s"),
        ("smallest normal force", contact.get("min_normal_N"), "N"),
        ("rise fit n (constant moments: 1)", _pm(rise.get("n"), rise.get("n_err")), ""),
        ("rise fit t0", _pm(rise.get("t0"), rise.get("t0_err")), "s"),
        ("rise fit: t0 past the last frame", rise.get("t0_beyond_data_s"), "s"),
        ("theta ~ (t0 - t)^n, n (constant moments: 2, air layer: 1/3)",
         _pm(theta_fit.get("n"), theta_fit.get("n_err")), ""),
        ("phi' ~ (t0 - t)^-n, n (constant moments: 1, air layer: 1/6)",
         _pm(phidot_fit.get("n"), phidot_fit.get("n_err")), ""),
        ("spin time: the end of the rolling", end.get("spin_time_s"), "s"),
        ("theta at the end of the rolling", end.get("theta_deg"), "deg"),
        ("final precession rate |phi'|/2pi (mean over its last 4 periods)", end.get("final_precession_hz"), "Hz"),
        ("peak precession rate |phi'|/2pi", end.get("peak_precession_hz"), "Hz"),
    ]
    for mu, onset in (contact.get("slip_onset_s") or {}).items():
        rows.append((f"slip onset, mu = {mu}", onset, "s"))
    body = "".join(f"<tr><td>{escape(k)}</td><td>{_fmt(v)}</td><td>{escape(u)}</td></tr>" for k, v, u in rows)
    return f"<table><tr><th>metric</th><th>value</th><th>unit</th></tr>{body}</table>"


def _fmt_digits(value, digits):
    return None if value is None else f"{value:.{digits}g}"


def _range(block, label):
    lo, hi = block.get(f"ratio_{label}_p5"), block.get(f"ratio_{label}_p95")
    return None if lo is None or hi is None else f"{lo:.4g} - {hi:.4g}"


def _pm(value, err):
    return None if value is None else (f"{value:.5g} \u00b1 {err:.2g}" if err is not None else value)


def _audio(section):
    audio = section["audio"] or {}
    items = []
    for entry in audio.get("files", []):
        src = f"{section['audio_href']}/{entry['path']}"
        extra = ""
        if entry.get("check"):
            extra = (f", tracked pitch vs intended: median |error| "
                     f"{_fmt(entry['check'].get('median_abs_cents'))} cents")
        if entry.get("spectral_centroid_hz") is not None:
            extra += f", spectral centroid {_fmt(entry['spectral_centroid_hz'])} Hz"
        items.append(f'<div class="audio"><b>{escape(entry["kind"])}</b> ({escape(entry["path"])}, '
                     f'{entry["sample_rate"]} Hz, {_fmt(entry["duration_s"])} s, factor {_fmt(entry["factor"])}'
                     f'{extra})<br><audio controls preload="metadata" src="{escape(src)}"></audio></div>')
    return "".join(items) or '<p class="note">No audio rendered for this scene.</p>'


def _figures(figures):
    """``[(href, caption)]`` as figures with their captions."""
    return "".join(f'<figure><img src="{escape(src)}" alt="{escape(caption)}" loading="eager">'
                   f'<figcaption>{escape(caption)}</figcaption></figure>' for src, caption in figures)


def _page(title, top, body):
    """A whole page: ``top`` (its heading), the load status the browser check fills, ``body``."""
    return ("<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{title}</title><style>{STYLE}</style></head><body>{top}"
            f"<p id=\"load-status\" class=\"note\">loading&hellip;</p>{body}{LOAD_CHECK}</body></html>\n")


def _section(section):
    name = escape(section["name"])
    return (f'<section id="{name}"><h2>{name}</h2>{_metrics(section)}<h3>Audio</h3>{_audio(section)}'
            f"<h3>Figures</h3>{_figures(section['figures'])}</section>")


def _comparison(sections, comparisons):
    head = ("<tr><th>scene</th><th>E (Pa)</th><th>stop</th><th>forced/psi' median</th>"
            "<th>forced/wobble median</th><th>natural (Hz)</th><th>forced amplitude (m)</th>"
            "<th>natural amplitude (m)</th></tr>")
    rows = []
    for s in sections:
        a = s["analysis"] or {}
        forced, natural = a.get("forced", {}), a.get("natural", {})
        rows.append(f"<tr><td><a href=\"#{escape(s['name'])}\">{escape(s['name'])}</a></td>"
                    f"<td>{_fmt(s['run']['scene']['disk']['E'])}</td><td>{escape(s['run']['stop_reason'])}</td>"
                    f"<td>{_fmt(forced.get('ratio_psidot_median'))}</td>"
                    f"<td>{_fmt(forced.get('ratio_wobble_pred_median'))}</td><td>{_fmt(natural.get('hz'))}</td>"
                    f"<td>{_fmt(forced.get('amplitude_m'))}</td><td>{_fmt(natural.get('amplitude_m'))}</td></tr>")
    table = f"<table>{head}{''.join(rows)}</table>"
    pairs = "".join(
        f"<tr><td>{escape(c['b'])} vs {escape(c['a'])}</td><td>{_fmt(c['E_ratio'])}</td>"
        f"<td>{_fmt(c['forced_hz_ratio']['median'])}</td><td>{_fmt(c['natural_hz_ratio']['median'])}</td>"
        f"<td>{_fmt(c['forced_amplitude_ratio'])}</td><td>{_fmt(c['natural_amplitude_ratio'])}</td></tr>"
        for c in comparisons)
    if pairs:
        table += ("<h3>Material pairs</h3><table><tr><th>pair</th><th>E ratio</th><th>forced frequency ratio</th>"
                  "<th>natural frequency ratio</th><th>forced amplitude ratio</th><th>natural amplitude ratio</th>"
                  f"</tr>{pairs}</table>")
    return table


def _number(value, unit):
    if isinstance(value, list) and len(value) == 2 and all(isinstance(v, (int, float)) for v in value):
        text = f"{_fmt(float(value[0]))} &ndash; {_fmt(float(value[1]))}"
    elif isinstance(value, (list, dict)):
        return f"{len(value)} entries (claims.json)"
    else:
        text = _fmt(float(value) if isinstance(value, int) and not isinstance(value, bool) else value)
    plain = unit.split(" (")[0]
    return text if plain in ("1", "name", "") or isinstance(value, str) else f"{text} {escape(unit)}"


def _bold(text, bold):
    return f"<b>{text}</b>" if bold else text


def _claims(claims):
    """The claims table (``reports/claims.json``) and the structural facts, as HTML."""
    rows = []
    for row in claims["claims"]:
        verdict = row["verdict"]
        numbers = "".join(f"<li>{_bold(escape(key), key in row['decisive'])}: "
                          f"{_number(value, row['units'].get(key, ''))}</li>" for key, value in row["numbers"].items())
        rows.append(f'<tr><td>{escape(row["id"])}</td><td>{escape(row["claim"])}<br>'
                    f'<span class="why">{escape(row["why"])}</span></td><td>{escape(row["figure"])}</td>'
                    f'<td class="verdict {VERDICT_CLASS[verdict]}">{escape(verdict or "no verdict")}</td>'
                    f'<td><ul>{numbers}</ul></td><td>{escape(", ".join(row["scene"]) or "none")}</td></tr>')
    rules = "; ".join(f"{escape(name)} = {_fmt(t['value'])}: {escape(t['rule'])}"
                      for name, t in claims["thresholds"].items())
    facts = "".join(f"<li>{escape(note)}</li>" for note in claims["structural_facts"]["notes"])
    return ('<div id="claims"><h2>The paper&#x27;s claims</h2>'
            f'<p class="note">{escape(claims["paper"])}: one row per claim, each verdict from the measured numbers '
            f'by the same thresholds ({rules}). All numbers, with units, are in claims.json.</p>'
            '<table class="claims"><tr><th>#</th><th>claim (and why the verdict)</th><th>figure</th>'
            f'<th>verdict</th><th>numbers (in bold: those the verdict is decided on)</th><th>scene</th></tr>'
            f'{"".join(rows)}</table>'
            f'<h3>Structural facts</h3><ul class="note">{facts}</ul></div>')


def index_page(sections, comparisons, *, claims=None):
    """The whole page as a string.

    Parameters
    ----------
    sections : list of dict
        Per scene: ``name``, ``run`` (run.json), ``analysis`` (analysis.json or None),
        ``audio`` (audio.json or None), ``figures`` ([(href, caption)]), ``audio_href``
        (folder of the WAVs relative to the page).
    comparisons : list of dict
        Material comparisons (data/compare/*.json).
    claims : dict, keyword-only, optional
        The verdicts on the paper's claims (:func:`pipeline.report.claims.paper_claims`),
        drawn first, before the scenes.
    """
    nav = "".join(f'<a href="#{escape(s["name"])}">{escape(s["name"])}</a>' for s in sections)
    if claims is not None:
        nav = '<a href="#claims">claims</a>' + nav
    return _page("euler-disk report",
                 "<h1>euler-disk: the deformable Euler disk</h1>"
                 "<p class=\"note\">Model: Villanueva &amp; Epstein, Phys. Rev. E 71, 066609 (2005). "
                 "Every number below is measured by the pipeline on its own simulations.</p>"
                 f"<nav>{nav}</nav>",
                 f"{_claims(claims) if claims is not None else ''}<h2>All scenes</h2>"
                 f"{_comparison(sections, comparisons)}{''.join(_section(s) for s in sections)}")


def listen_page(summary, *, audio_href, figures):
    """The page of one analysed recording (``euler-disk listen``) as a string.

    Parameters
    ----------
    summary : dict
        listen.json.
    audio_href : str
        The recording, relative to the page.
    figures : list of (href, caption)
    """
    fit, track = summary["fit"], summary["track"]
    rows = [("rise exponent n", _pm(fit["n"], fit["n_err"])), ("finite time t0 (s from the file's start)",
            _pm(fit["t0"], fit["t0_err"])), ("tone ends (s)", _pm(summary["end_s"], summary["end_err_s"])),
            ("frequency at the start of the whirr (Hz)", _fmt(track["f_start_hz"])),
            ("frequency at its end (Hz)", _fmt(track["f_end_hz"])), ("frames", _fmt(track["frames"])),
            ("median 1-sigma of a frame (Hz)", _fmt(track["f_err_median_hz"])),
            ("heard in", "the signal" if summary["settings"]["heard_in"] == "signal" else
             "its power's envelope (a rattle: no line at its rate in the signal)")]
    room = fit.get("room")
    if room is not None:
        rows.append(("the room's delay of the track, by which t0 is corrected (ms)",
                     _pm(1e3 * room["delay_s"], 1e3 * room["delay_err_s"])))
    table = "".join(f"<tr><td>{escape(k)}</td><td>{v}</td></tr>" for k, v in rows)
    name = escape(summary["audio"]["path"])
    return _page(f"euler-disk listen: {name}", f"<h1>The rising pitch of {name}</h1>",
                 f'<div class="audio"><audio controls preload="metadata" src="{escape(audio_href)}"></audio></div>'
                 f"<table><tr><th>measure</th><th>value</th></tr>{table}</table>"
                 "<p class=\"note\">f = A (t0 - t)^-n fitted to the whirr's fundamental; the uncertainties are the "
                 "larger of the fit's 1-sigma and a block bootstrap's, the spread over fitted spans and, for t0, half "
                 f"the room's tail read after the stop, in quadrature.</p>{_figures(figures)}")


def fit_page(summary, *, figure):
    """The page of one fit of a scene to a recording (``euler-disk fit``) as a string.

    Parameters
    ----------
    summary : dict
        fit.json.
    figure : str
        The measured and fitted tracks with the residuals (fit.png), relative to the page.
    """
    rows = "".join(f"<tr><td>{escape(name)}</td><td>{_pm(p['value'], p['err'])}</td><td>{_fmt(p['fit_err'], 2)}</td>"
                   f"<td>{_fmt(p['span_spread'], 2)}</td><td>{_fmt(p['start'])}</td></tr>"
                   for name, p in summary["parameters"].items())
    offset = summary["offset_s"]
    note = (f"Observable: {escape(summary['observable'])} x {summary['factor']:g}; clock offset "
            f"{_pm(offset['value'], offset['err'])} s ({'fitted' if offset['fitted'] else 'the track starts the scene'}); "
            f"residual rms {_fmt(summary['residual_rms_hz'])} Hz over {summary['frames']} frames, reduced chi-square "
            f"{_fmt(summary['chi2_reduced'])}, {summary['simulations']} simulations in {_fmt(summary['wall_s'], 3)} s.")
    scene = escape(summary["scene"])
    compared = ""
    if summary["verdict"] is not None:
        def fitted(parameters):
            return "; ".join(f"{escape(key)} = {_pm(p['value'], p['err'])}" for key, p in parameters.items())

        cells = "".join(f"<tr><td>{escape(h['spec'])}</td><td>{fitted(h['parameters'])}</td>"
                        f"<td>{_fmt(h['residual_rms_hz'])}</td><td>{_fmt(h['delta_bic'], 3)}</td></tr>"
                        for h in summary["hypotheses"])
        compared = ("<h2>Which hypothesis explains the track</h2><table><tr><th>hypothesis (--free)</th>"
                    "<th>fitted</th><th>residual rms, Hz</th><th>information criterion over the preferred</th></tr>"
                    f"{cells}</table><p class=\"note\">{escape(summary['verdict'][:1].upper() + summary['verdict'][1:])}; "
                    "the fit below is the preferred one's.</p>")
    return _page(f"euler-disk fit: {scene}", f"<h1>Scene '{scene}' fitted to {escape(summary['listen'])}</h1>",
                 compared + "<table><tr><th>value</th><th>fitted</th><th>covariance 1-sigma</th><th>span spread</th>"
                 f"<th>start</th></tr>{rows}</table><p class=\"note\">{note}</p>"
                 + _figures([(figure, "The measured track, the fitted model's as the frames see it, and the residuals")]))
