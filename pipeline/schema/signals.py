"""The signals a run can store in ``trajectory.npz``, and which of them each later stage reads.

``solver.store`` names the signals a scene keeps (``t`` always); :func:`missing_reads` says
what a requested analysis or render would miss, so that a scene which could not be analyzed
or heard is refused when it is loaded, not after its simulation. The report draws the
figures whose signals are stored (:data:`pipeline.stages.report.FIGURE_READS`).
"""
from ..physics.modes import member_names

#: Signals of every run, in ``trajectory.npz``'s order (units: :class:`pipeline.simulation.Trajectory`).
SIGNALS = ("t", "x1", "y1", "z1", "phi", "theta", "psi", "w1", "phidot", "thetadot", "psidot", "w1dot",
           "Fx", "Fy", "Fz", "energy", "dissipated")
#: Signals a run under Coulomb contact adds: the slip velocity of the material point at P, m/s.
SLIP_SIGNALS = ("slip_x", "slip_y")

#: What each analysis of the analyze stage reads besides ``t`` (:func:`pipeline.analysis.measure.measure`).
ANALYSIS_READS = {
    "forced": ("w1", "theta", "phidot", "psidot", "Fx", "Fy", "Fz"),
    "natural": ("w1", "theta", "phidot", "thetadot"),
    "contact": ("Fx", "Fy", "Fz"),
    "rise_fit": ("theta", "phidot", "psidot"),
}
#: What each render reads besides ``t`` and the analysis' tracks (:mod:`pipeline.audio.renders`),
#: in the order the renders are made (``modal``, the plate model's, also every member's rate:
#: :func:`missing_reads`).
AUDIO_READS = {"physical": ("Fz",), "pitch": (), "audification": ("w1",), "modal": ("w1dot",)}
#: The renders (``audio.kinds``), and those made when the scene names none.
KINDS, DEFAULT_KINDS = tuple(AUDIO_READS), ("physical", "pitch")


def signals_of(law, modes=None):
    """Every signal a run under contact ``law`` (``rolling`` or ``coulomb``) holds, in order; with the
    plate model's ``modes`` (list of (n, s)), its members after the first (which is ``w1``): each
    coordinate (m) and its rate (``...dot``, m/s)."""
    extra = tuple(name + rate for name in member_names(modes)[1:] for rate in ("", "dot")) if modes else ()
    return (SIGNALS + SLIP_SIGNALS if law == "coulomb" else SIGNALS) + extra


def requested_kinds(audio):
    """The renders a scene's free-form ``audio:`` value asks for (None, or no ``kinds``: the
    default ones); names that are no render are left to the render stage to refuse."""
    kinds = audio.get("kinds", DEFAULT_KINDS) if isinstance(audio, dict) else DEFAULT_KINDS
    kinds = [kinds] if isinstance(kinds, str) else kinds if isinstance(kinds, (list, tuple)) else ()
    return tuple(kind for kind in KINDS if kind in kinds)


def missing_reads(stored, analyses, kinds, modes=None):
    """What the stored signals lack for each requested reader.

    Parameters
    ----------
    stored : collection of str
        The signals a run keeps.
    analyses : iterable of str
        Requested analyses (keys of :data:`ANALYSIS_READS`).
    kinds : iterable of str
        Requested renders (keys of :data:`AUDIO_READS`).
    modes : list of (n, s), optional
        The plate model's modes, whose members' rates the ``modal`` render reads too.

    Returns
    -------
    list of (str, str, tuple of str)
        ``(section, name, lacking)`` per reader that lacks a signal, e.g.
        ``("analysis", "natural", ("w1", "thetadot"))`` or ``("audio.kinds", "physical", ("Fz",))``;
        empty when every reader has what it reads.
    """
    readers = [("analysis", name, ANALYSIS_READS[name]) for name in analyses]
    rates = tuple(name + "dot" for name in member_names(modes)[1:]) if modes else ()
    readers += [("audio.kinds", kind, AUDIO_READS[kind] + (rates if kind == "modal" else ())) for kind in kinds]
    missing = []
    for section, name, reads in readers:
        lacking = tuple(signal for signal in reads if signal not in stored)
        if lacking:
            missing.append((section, name, lacking))
    return missing
