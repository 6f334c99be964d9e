import copy
import warnings

import numpy as np
import pytest
from scipy import signal

from pipeline.scene import paper_scene, scene_from_dict


#: A value for :func:`with_changes` that removes the key.
DELETE = object()


def with_changes(base, changes):
    """A deep copy of the mapping ``base`` with ``{dotted.path: value}`` set (DELETE removes the key).

    Unlike ``--set`` this checks nothing, so tests can plant unknown or malformed keys.
    """
    data = copy.deepcopy(base)
    for path, value in changes.items():
        *heads, last = path.split(".")
        node = data
        for head in heads:
            node = node.setdefault(head, {})
        if value is DELETE:
            del node[last]
        else:
            node[last] = value
    return data


def make_scene(name="test", **changes):
    """The paper's pseudosteady scene for 1 s, with nested ``changes`` merged in."""
    return scene_from_dict(paper_scene(**{"t_end": 1.0, **changes}), name=name)


#: Real disks at their own scale (the paper's disk is 50 times the toy's mass): the commercial
#: Euler's disk (a 75 mm, 12.7 mm thick steel disk) and a 24 mm cupronickel coin, with small
#: constant moments.
REAL_DISKS = {
    "toy": {"disk": {"E": 200e9, "rho": 7860, "nu": 0.30, "R": 0.0375, "c": 0.0127},
            "dissipation": {"d": [4e-4, 4e-5, 0], "beta": 100}},
    "coin": {"disk": {"E": 140e9, "rho": 8900, "nu": 0.34, "R": 0.012, "c": 0.00175},
             "dissipation": {"d": [1e-6, 1e-7, 0], "beta": 1}},
}


def real_disk(name, **changes):
    """The real disk ``name`` of :data:`REAL_DISKS` from 20 deg, pseudosteady, for 100 s, with ``changes``."""
    data = {**REAL_DISKS[name], "initial": {"kind": "pseudosteady", "theta_deg": 20}, "t_end": 100.0, **changes}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the toy is a thick disk: the thin-plate warning
        return scene_from_dict(data, name=name)


@pytest.fixture
def scene_factory():
    return make_scene


def rattle_of(rate, sr, *, kind="clicks", jitter=0.0, snr_db=20.0, rng):
    """An independent recording of a disk heard as a rattle at ``rate`` (Hz per sample, 0 where
    silent), which holds no line at that rate: a train of impacts, each ringing at 2 kHz for 2 ms
    (``kind="clicks"``; their times jittered by ``jitter`` of a period), or band noise (1-4 kHz)
    whose power the rate modulates by half (``"modulated"``); through a room (RT60 0.3 s, clicks
    only), a phone's high-pass at 150 Hz, and white noise at ``snr_db``. Full scale 0.5."""
    on = rate > 0
    phase = np.cumsum(rate) / sr
    if kind == "clicks":
        hits = np.flatnonzero(np.diff(np.floor(phase)) > 0)
        hits = np.clip(hits + (rng.normal(0.0, jitter, hits.size) * sr / rate[hits]).astype(int), 0, rate.size - 1)
        x = np.zeros(rate.size)
        x[hits] = rng.uniform(0.5, 1.5, hits.size)
        k = np.arange(int(0.02 * sr)) / sr
        x = signal.fftconvolve(x, np.sin(2 * np.pi * 2000.0 * k) * np.exp(-k / 0.002))[:rate.size]
        tail = np.arange(int(0.3 * sr)) / sr
        response = rng.standard_normal(tail.size) * np.exp(-6.9 * tail / 0.3)
        response[0] = 20.0
        x = signal.fftconvolve(x, response)[:rate.size]
    else:
        carrier = signal.sosfilt(signal.butter(2, [1000.0, 4000.0], btype="band", fs=sr, output="sos"),
                                 rng.standard_normal(rate.size))
        x = carrier * (1.0 + 0.5 * np.sin(2 * np.pi * phase)) * on
    x = signal.sosfiltfilt(signal.butter(2, 150.0, btype="high", fs=sr, output="sos"), x)
    x = x + rng.standard_normal(rate.size) * np.std(x[on]) * 10 ** (-snr_db / 20)
    return x / np.abs(x).max() * 0.5
