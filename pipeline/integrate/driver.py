"""One driver for every integration: a stepper's chunks, the events, segments and the stop.

A *system* (:class:`System`) is what the driver knows of a model: its event names, which
of them end the run and which end a *segment* (a stretch of constant discrete state, such
as the exact friction law's signs), and the rules that start the first segment and pick the
next. A *stepper* (:mod:`pipeline.integrate.steppers`) advances the state from one event or
chunk boundary to the next and writes the samples on the way: the project's compiled loop,
or scipy's ``solve_ivp`` on the same right-hand side. :func:`run` composes them, so every
integration, whatever its stepper, chains segments, watches for chatter and names its stop
the same way.

The discrete segment state lives in the parameter vector ``p`` (the kernels read it there);
:func:`run` works on its own copy and records the parameters of every segment in
:attr:`Solution.pieces`, so the observables of each sample can be evaluated with the
parameters it was integrated with.
"""
from __future__ import annotations

import collections
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import rk

#: This many segment switches within CHATTER_SPAN x max(1, t) seconds end the run
#: (``friction_chatter``: the discrete state no longer settles, a Zeno-like cascade).
CHATTER_SWITCHES, CHATTER_SPAN = 200, 1e-9


class ChatterGuard:
    """Watches the times of segment switches for a Zeno-like cascade (see CHATTER_SWITCHES)."""

    def __init__(self):
        self.recent = collections.deque(maxlen=CHATTER_SWITCHES)

    def switched(self, t):
        """Record a switch at ``t`` (s); True when the run should stop as ``friction_chatter``."""
        self.recent.append(t)
        return (len(self.recent) == self.recent.maxlen
                and self.recent[-1] - self.recent[0] <= CHATTER_SPAN * max(1.0, t))


@dataclass(frozen=True)
class System:
    """A model as the driver sees it.

    Attributes
    ----------
    rhs, events : numba dispatchers
        The right-hand side and the event functions, in the contract of
        :mod:`pipeline.integrate.rk`.
    event_names : tuple of str
        Names of the events; the first ``n_stop_events`` end the run, event
        ``n_stop_events + i`` ends a segment by switching term ``i``.
    n_stop_events : int
    segment_kinds : tuple of str
        What :attr:`switch` can return (every kind is counted, zeros included).
    start : callable
        ``start(y, p)``: set the first segment's discrete state in ``p`` (and ``y``), in place.
    switch : callable
        ``switch(term, y, p) -> kind``: the next segment after term ``term``'s event, in place.
    watched_events : callable
        ``watched_events(p) -> [(index, g)]``: the events a stepper that evaluates them one at
        a time (scipy) must watch, each with a Python function ``g(y, p)`` whose fall through
        zero is event ``index``.
    """

    rhs: Callable
    events: Callable
    event_names: tuple
    n_stop_events: int
    segment_kinds: tuple
    start: Callable
    switch: Callable
    watched_events: Callable


@dataclass(frozen=True)
class Problem:
    """One integration: a system, its start and its constant arguments.

    Attributes
    ----------
    system : System
    y0 : ndarray, shape (n,)
        Start, in the integrator's coordinates.
    p : ndarray
        Parameters (its segment slots are set by ``system.start``).
    t_end : float
        End time, s.
    fs : float
        Sample rate, Hz: sample k is at t = k dt, dt = 1 / fs.
    n_samples : int
        Samples in [0, t_end].
    rtol : float
    atol : ndarray, shape (n,)
    """

    system: System
    y0: np.ndarray
    p: np.ndarray
    t_end: float
    fs: float
    n_samples: int
    rtol: float
    atol: np.ndarray

    @property
    def dt(self):
        """Sample spacing, s."""
        return 1.0 / self.fs


@dataclass
class Solution:
    """What :func:`run` returns.

    Attributes
    ----------
    y : ndarray, shape (k, n)
        The samples up to the stop, integrator coordinates.
    stop_reason : str
        ``t_end``, an event's name, ``friction_chatter`` or the stepper's own reason.
    t_stop : float
        Time the integration ended, s.
    y_stop : ndarray, shape (n,)
        State at ``t_stop``.
    pieces : list of (int, ndarray)
        ``(first sample, parameters)`` of each segment, ascending.
    segments : dict of str to int
        Switches into each of ``system.segment_kinds``.
    stats : dict
        The stepper's counters.
    compile_s, run_s : float
        Wall time of the stepper's preparation (compilation or cache load) and of the run, s.
    """

    y: np.ndarray
    stop_reason: str
    t_stop: float
    y_stop: np.ndarray
    pieces: list
    segments: dict
    stats: dict = field(default_factory=dict)
    compile_s: float = 0.0
    run_s: float = 0.0


def run(problem, stepper, *, progress=None):
    """Integrate ``problem`` with ``stepper`` to its end or its first stop.

    Parameters
    ----------
    problem : Problem
    stepper : pipeline.integrate.steppers.Stepper
        Advances the state between events; see :mod:`pipeline.integrate.steppers`.
    progress : callable, optional, keyword-only
        Called as ``progress(t, t_end)`` (s) after every chunk and segment.

    Returns
    -------
    Solution
        Samples up to the stop, whatever stopped it.
    """
    system = problem.system
    y, p = problem.y0.copy(), problem.p.copy()
    samples = np.empty((problem.n_samples, y.size))
    compile_s = stepper.prepare(problem)
    first_switch = rk.EVENT0 + system.n_stop_events

    tick = time.perf_counter()
    stepper.begin()
    try:  # the stepper releases what it holds (scipy's warning capture) whatever ends the run
        system.start(y, p)
        pieces = [(0, p.copy())]
        segments = dict.fromkeys(system.segment_kinds, 0)
        chatter = ChatterGuard()
        t, h, k, reason = 0.0, 0.0, 0, None
        while reason is None:
            status, t, h, k = stepper.advance(problem, t, y, h, p, k, samples)
            if status >= first_switch:
                segments[system.switch(status - first_switch, y, p)] += 1
                pieces.append((k, p.copy()))
                if chatter.switched(t):
                    reason = "friction_chatter"
            elif status >= rk.EVENT0:
                reason = system.event_names[status - rk.EVENT0]
            elif status != rk.PAUSED:
                reason = stepper.reason(status)
            if progress is not None:
                progress(t, problem.t_end)
        run_s = time.perf_counter() - tick
    finally:
        stepper.end()
    return Solution(y=samples[:k], stop_reason=reason, t_stop=float(t), y_stop=y, pieces=pieces,
                    segments=segments, stats=stepper.counters(), compile_s=compile_s, run_s=run_s)
