"""The stress study's scenes (variations of the paper's) and what every section shares."""
import copy
import math
import warnings

import numpy as np

from ...physics.friction import DEFAULT_WIDTH as DEFAULT_SIGN_WIDTH
from ...scene import PAPER_SCENE as PAPER_BASE
from ...scene import scene_from_dict


#: The paper's pseudosteady scene with its solver settings spelled out; every stress scene is a
#: variation of it.
PAPER_SCENE = {
    **copy.deepcopy(PAPER_BASE),
    "model": "flexible",
    "friction": {"sign": "smooth", "width": DEFAULT_SIGN_WIDTH},
    "solver": {"rtol": 1e-10, "fs": None, "theta_min_deg": 1.0, "max_steps": 20_000_000, "method": "auto"},
}


PAPER_MASS = 7860 * 0.01 * math.pi * 0.5 ** 2      # kg


PAPER_MGR = PAPER_MASS * 9.81 * 0.5                # N m, scale of the dissipative moments


#: The variations of the paper scene named in the README.
PAPER_VARIANTS = {
    "pseudosteady": {},
    "soft": {"disk": {"E": 96.5e9}},
    "nonsteady": {"dissipation": {"d": [15, 1.5, 0]},
                  "initial": {"kind": "axis_spin", "theta_deg": 20, "omega": -1.5, "P": [1.0, 1.0],
                              "phi_deg": 0, "psi_deg": 0}},
    "conservative": {"dissipation": {"d": [0, 0, 0], "beta": 0}},
}


def merge(base, changes):
    out = copy.deepcopy(base)
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict) and key != "initial":
            out[key] = merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def paper_scene(variant="pseudosteady", name=None, **changes):
    """A validated :class:`~pipeline.scene.Scene`: a paper variant with nested ``changes``."""
    data = merge(merge(PAPER_SCENE, PAPER_VARIANTS[variant]), changes)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return scene_from_dict(data, name=name or variant)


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
