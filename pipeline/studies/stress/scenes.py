"""The stress study's scenes (variations of the paper's) and what every section shares."""
import math
import warnings

import numpy as np

from ...scene import project_scene, scene_from_dict


def variant_scene(variant="pseudosteady", name=None, **changes):
    """A validated :class:`~pipeline.scene.Scene`: the project's scene ``variant`` with ``changes``.

    ``changes`` as in :func:`pipeline.scene.project_scene` (a mapping is merged key by key
    into its section, ``initial`` replaced whole).
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return scene_from_dict(project_scene(variant, **changes), name=name or variant)


def paper_scales():
    """``(m, m g R)`` of the paper's disk, kg and N m: the scales of the dissipation the fuzz draws."""
    scene = variant_scene()
    return scene.disk.mass, scene.disk.mass * scene.g * scene.disk.R


def rel_distance(a, b, names, *, start=0.0):
    """Per signal max |a - b| / max |b| over the samples both hold (and t >= ``start``)."""
    n = min(len(a["t"]), len(b["t"]))
    keep = b["t"][:n] >= start
    out = {}
    for name in names:
        x, ref = np.asarray(a[name][:n])[keep], np.asarray(b[name][:n])[keep]
        scale = float(np.max(np.abs(ref), initial=0.0))
        out[name] = float(np.max(np.abs(x - ref), initial=0.0) / scale) if scale > 0 else float(np.max(np.abs(x - ref), initial=0.0))
    return out


def finite_run(traj):
    """True when every sample, the stop time and every check is finite."""
    if not math.isfinite(traj.t_stop):
        return False
    if not all(np.all(np.isfinite(v)) for v in traj.signals.values()):
        return False
    return all(math.isfinite(v) for v in traj.checks.values())


def say_to(progress):
    return progress if progress is not None else (lambda msg: None)
