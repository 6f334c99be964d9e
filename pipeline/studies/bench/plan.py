"""The benchmark's plan: its scenes, methods, tolerance grids, caps and reference tolerances."""
import copy
import dataclasses

from ...scene import Scene, project_scene, scene_from_dict


#: The benchmark scenes: which of the project's scenes (``params.yaml``) each varies, and how
#: (:func:`pipeline.scene.project_scene`).
BENCH_SCENES = {
    "pseudosteady": ("pseudosteady", {}),
    "nonsteady": ("nonsteady", {}),
    "smooth": ("pseudosteady", {"t_end": 8.0, "friction": {"sign": "smooth", "width": 0.1}}),
    "pseudosteady_exact": ("pseudosteady", {"friction": {"sign": "exact"}}),
}


def bench_scene_data(name):
    """The benchmark scene ``name`` as a plain scene mapping."""
    base, changes = BENCH_SCENES[name]
    return project_scene(base, **changes)


#: The project's integrator as the scene asks (``solver.method``, default ``auto``), and the
#: same loop held to DOP853 (what the automatic switch to Rodas5P buys).
OURS, OURS_EXPLICIT = "ours", "ours_dop853"


PROJECT_METHODS = {OURS: None, OURS_EXPLICIT: "dop853"}

SCIPY_METHODS = ("RK45", "DOP853", "Radau", "LSODA")

#: Compiled peers on the same right-hand side, called as a C function (no Python per step):
#: numbalsoda's LSODA (the Fortran code scipy's LSODA wraps) and its C++ DOP853. Run where
#: numbalsoda is installed (the ``bench`` extra).
COMPILED_METHODS = ("numbalsoda_LSODA", "numbalsoda_DOP853")

#: The methods the project is measured against.
PEER_METHODS = SCIPY_METHODS + COMPILED_METHODS

METHODS = tuple(PROJECT_METHODS) + PEER_METHODS

REF_RTOL = 1e-13            # the project's reference run


SELF_CHECK_RTOL = 3e-14     # its self-convergence check

DOP853_CHECK_RTOL = 1e-13   # scipy DOP853 check where the motion is not stiff (same tableau, independent code)

RADAU_CHECK_RTOL = 1e-10    # scipy Radau check where it is (independent method; the slowest run of the benchmark)

#: A peer's sweep ends after this many failed runs in a row (a stiff knee held by stability, a
#: step-count limit): its tighter tolerances fail the same way.
FAILED_IN_A_ROW = 3


#: Skip a method's remaining (tighter) tolerances once one of its runs took longer, s. Above the
#: ~3 s of scipy's LSODA at 1e-8 to 1e-11 on the paper's scene (which first reach its 1e-6 error),
#: with room for a busy machine: at 4 s one slow run had ended the sweep before them.
SCIPY_CAP_S = 6.0

#: A single peer run is stopped after this long, s (it reports ``over the wall cap`` and is
#: scored on the samples it reached, i.e. invalid): explicit methods on a stiff knee take
#: minutes to hours at any tolerance (their step is held by stability, not accuracy).
SCIPY_RUN_CAP_S = 8.0

#: scipy's explicit methods on a stiff scene (its reference took implicit steps) are stopped
#: after this long, s: held by stability on the stiff stretches, no tolerance of theirs
#: finishes (RK45 and DOP853 run past an 8 s cap at 1e-3 on every stiff scene), and two seconds
#: show it as eight do.
STIFF_EXPLICIT_RUN_CAP_S = 2.0
EXPLICIT_SCIPY_METHODS = ("RK45", "DOP853")

#: A reference check is stopped after this long, s (it is then recorded as unfinished): Radau's,
#: the independent method, gets minutes; DOP853's, run where the motion is not stiff, seconds.
CHECK_RUN_CAP_S = {"Radau": 150.0, "DOP853": 20.0}

#: ``bench --quick``: the paper's scene at full length, three tolerances, ours and the fastest
#: peers (scipy's fastest on the stiff scenes, and the compiled ones), no Radau check, the side
#: checks on the first QUICK_T_END s.
QUICK_SCENES = ("pseudosteady",)

QUICK_T_END = 0.5

_DECADES = [10.0 ** -k for k in range(3, 13)]            # 1e-3 .. 1e-12


_HALF_DECADES = [10.0 ** (-k / 2) for k in range(6, 25)]  # 1e-3, 3.2e-4, ..., 1e-12

#: Tolerance grids of the full run (each method as far as it goes in a bounded time).
FULL_TOLERANCES = {
    OURS: _HALF_DECADES,
    OURS_EXPLICIT: [10.0 ** -k for k in (4, 7, 10)],         # what the switch buys: a few points suffice
    "RK45": [10.0 ** -k for k in range(3, 11)],     # 1e-3 .. 1e-10 (5th order: slow when tight)
    "DOP853": _DECADES,
    "Radau": [10.0 ** -k for k in range(3, 11)],    # 1e-3 .. 1e-10 (slow when tight)
    "LSODA": [10.0 ** -k for k in range(3, 12)],    # 1e-3 .. 1e-11
    "numbalsoda_LSODA": _DECADES,
    "numbalsoda_DOP853": _DECADES,
}


QUICK_METHODS = (OURS, "LSODA") + COMPILED_METHODS

QUICK_TOLERANCES = {m: [1e-4, 1e-7, 1e-11] for m in METHODS}


def bench_scenes(scenes=None, *, quick=False):
    """The scenes to benchmark, as ``{name: Scene}``.

    ``scenes`` may be None (all of :data:`BENCH_SCENES`; :data:`QUICK_SCENES` with ``quick``),
    a list of names of :data:`BENCH_SCENES` or of :class:`Scene` objects, or a dict of name to
    a scene dict or :class:`Scene`.
    """
    if scenes is None:
        scenes = list(QUICK_SCENES if quick else BENCH_SCENES)
    if isinstance(scenes, dict):
        items = list(scenes.items())
    else:
        items = []
        for s in scenes:
            if isinstance(s, Scene):
                items.append((s.name, s))
            elif s in BENCH_SCENES:
                items.append((s, bench_scene_data(s)))
            else:
                raise ValueError(f"scenes: unknown benchmark scene {s!r}; choose from {sorted(BENCH_SCENES)}")
    out = {}
    for name, s in items:
        out[name] = s if isinstance(s, Scene) else scene_from_dict(copy.deepcopy(dict(s)), name=name)
    return out


def with_rtol(scene, rtol):
    """``scene`` with ``solver.rtol`` replaced."""
    return dataclasses.replace(scene, solver=dataclasses.replace(scene.solver, rtol=float(rtol)))
