"""Steppers: what advances a :class:`pipeline.integrate.driver.Problem` from event to event.

A stepper is driven by :func:`pipeline.integrate.driver.run` through five calls:

``prepare(problem) -> seconds``
    compile or load what the run needs (outside the timed run); returns the wall time.
``begin()`` / ``end()``
    reset the counters before the timed run / release what it held after it.
``advance(problem, t, y, h, p, k, samples) -> (status, t, h, k)``
    integrate from ``t`` with the state ``y`` (updated in place), the proposed step ``h``
    and the current segment's parameters ``p``, writing samples ``k, k+1, ...`` into
    ``samples``; stop at ``t_end`` (status ``rk.FINISHED``), at an event (``rk.EVENT0 + i``),
    at the end of a chunk (``rk.PAUSED``) or on failure (another code).
``reason(status) -> str``, ``counters() -> dict``
    the name of a failure code; the run's counters.

:class:`CompiledStepper` is the project's compiled loop (:mod:`pipeline.integrate.rk`);
:class:`ScipyStepper` is ``scipy.integrate.solve_ivp`` on the same compiled right-hand side,
the benchmark's Python-callback peer; :class:`NumbalsodaStepper` is numbalsoda's LSODA or
DOP853 (Fortran and C++) calling the same right-hand side as a C function, the compiled peer.
All see the same segments, because the driver, not the stepper, switches them.
"""
import contextlib
import ctypes
import math
import os
import sys
import time
import warnings

import numpy as np
from scipy.integrate import solve_ivp

from . import rk

#: Wall time of one call of the compiled loop, s: progress is reported, and Ctrl-C or SIGTERM
#: is acted on, between calls, so within about this long whatever a step costs.
CHUNK_SECONDS = 0.1
#: Accepted steps of the first call, and the bounds of the later ones (sized to CHUNK_SECONDS).
FIRST_CHUNK_STEPS, MIN_CHUNK_STEPS, MAX_CHUNK_STEPS = 20_000, 100, 1_000_000


class CompiledStepper:
    """The compiled adaptive loop of :func:`pipeline.integrate.rk.compile_loop`, in chunks.

    Parameters
    ----------
    loop : numba dispatcher
        A loop compiled for the problem's system.
    method : str, keyword-only
        ``dop853``, ``rodas5p`` or ``auto`` (:data:`pipeline.integrate.rk.METHODS`).
    max_steps : int, keyword-only
        Accepted steps after which the run stops as ``max_steps``.

    Each call of the loop takes about :data:`CHUNK_SECONDS`: its step budget follows the rate of
    the calls before (the chunks do not change the result; the loop carries its state across).
    """

    def __init__(self, loop, *, method="auto", max_steps=20_000_000):
        self.loop, self.method = loop, method
        self.max_steps = int(max_steps)
        self.chunk = FIRST_CHUNK_STEPS
        self.stats = np.zeros(rk.N_STATS, dtype=np.int64)
        self.carry = rk.new_carry(method)

    def prepare(self, problem):
        """Compile the loop (or load it from the cache) on an empty interval; the wall time, s."""
        tick = time.perf_counter()
        self.loop(0.0, problem.y0.copy(), 0.0, 0.0, problem.p.copy(), problem.rtol, problem.atol, problem.dt, 0,
                  np.empty((0, problem.y0.size)), 0, np.zeros(rk.N_STATS, dtype=np.int64), rk.new_carry(self.method))
        return time.perf_counter() - tick

    def begin(self):
        self.stats = np.zeros(rk.N_STATS, dtype=np.int64)
        self.carry = rk.new_carry(self.method)
        self.chunk = FIRST_CHUNK_STEPS

    def end(self):
        pass

    def advance(self, problem, t, y, h, p, k, samples):
        done = int(self.stats[rk.STEPS])
        budget = min(self.chunk, self.max_steps - done)
        if budget <= 0:
            return rk.MAX_STEPS, t, h, k
        tick = time.perf_counter()
        out = self.loop(t, y, h, problem.t_end, p, problem.rtol, problem.atol, problem.dt, k, samples, budget,
                        self.stats, self.carry)
        seconds, steps = time.perf_counter() - tick, int(self.stats[rk.STEPS]) - done
        if steps >= MIN_CHUNK_STEPS and seconds > 0.0:
            self.chunk = int(min(MAX_CHUNK_STEPS, max(MIN_CHUNK_STEPS, steps * CHUNK_SECONDS / seconds)))
        return out

    def reason(self, status):
        return rk.STATUS[status]

    def counters(self):
        """``steps``, ``rejected_steps``, ``rhs_evaluations``, ``implicit_steps``, ``method_switches``."""
        return dict(zip(rk.STATS, self.stats.tolist()))


class _OverTime(Exception):
    """Raised inside the right-hand side when a scipy run passes its wall cap."""


#: The scipy stepper reads the clock every this many right-hand side calls.
CLOCK_EVERY = 4096
#: The scipy stepper's status for a failed ``solve_ivp`` call (outside the loop's codes).
FAILED = -1


class ScipyStepper:
    """``scipy.integrate.solve_ivp(method)`` on the system's compiled right-hand side.

    One ``solve_ivp`` call per segment, with the events of ``system.watched_events`` as
    terminal events falling through zero; ``samples`` are filled at the problem's sample
    times (``t_eval``). A sample exactly at a segment switch starts the next segment, as in
    the compiled loop.

    Parameters
    ----------
    method : str
        A ``solve_ivp`` method: ``RK45``, ``DOP853``, ``Radau``, ``LSODA``, ...
    wall_cap : float, keyword-only
        Wall time, s, after which a run stops as ``failed: over the wall cap`` (the samples of
        its finished segments kept).
    """

    def __init__(self, method, *, wall_cap=math.inf):
        self.method, self.wall_cap = method, float(wall_cap)
        self.deadline = math.inf  # perf_counter() time at which the run is stopped
        self.message = None
        self._caught = self._warnings = None
        self._zero_counters()

    def _zero_counters(self):
        self.rhs_calls = self.event_calls = 0
        self.totals = {"nfev": 0, "njev": 0, "nlu": 0}
        self.n_warnings = 0

    def _rhs(self, problem, p):
        rhs, n = problem.system.rhs, problem.y0.size

        def f(t, y):
            self.rhs_calls += 1
            if self.rhs_calls % CLOCK_EVERY == 0 and time.perf_counter() > self.deadline:
                raise _OverTime
            out = np.empty(n)
            rhs(t, y, p, out)
            return out

        return f

    def _events(self, problem, p):
        def event(index, g):
            def fn(t, y):
                self.event_calls += 1
                return g(y, p)
            fn.index, fn.terminal, fn.direction = index, True, -1.0
            return fn

        return [event(index, g) for index, g in problem.system.watched_events(p)]

    def prepare(self, problem):
        """Compile (or load) the right-hand side for contiguous and strided states (Radau's
        finite-difference Jacobian passes strided columns) and the watched events; the wall time, s."""
        tick = time.perf_counter()
        p, y0 = problem.p.copy(), problem.y0
        f = self._rhs(problem, p)
        f(0.0, y0.copy())
        f(0.0, np.repeat(y0[:, None], 2, axis=1)[:, 0])
        for fn in self._events(problem, p):
            fn(0.0, y0)
        self._zero_counters()
        return time.perf_counter() - tick

    def begin(self):
        self._zero_counters()
        self.message = None
        self.deadline = time.perf_counter() + self.wall_cap
        self._warnings = warnings.catch_warnings(record=True)
        self._caught = self._warnings.__enter__()
        warnings.simplefilter("always")

    def end(self):
        self.deadline = math.inf
        if self._warnings is not None:
            self.n_warnings = len(self._caught)
            self._warnings.__exit__(None, None, None)
            self._warnings = self._caught = None

    def advance(self, problem, t, y, h, p, k, samples):
        events = self._events(problem, p)
        t_eval = np.arange(k, problem.n_samples) * problem.dt
        try:
            seg = solve_ivp(self._rhs(problem, p), (t, problem.t_end), y, method=self.method, t_eval=t_eval,
                            rtol=problem.rtol, atol=problem.atol, events=events)
        except _OverTime:
            self.message = "over the wall cap"
            return FAILED, t, h, k
        for key in self.totals:
            self.totals[key] += int(getattr(seg, key))
        ts, ys = np.asarray(seg.t), np.asarray(seg.y).reshape(y.size, -1)
        hit = [i for i, te in enumerate(seg.t_events or []) if len(te)]
        if seg.status == 1:
            i = hit[0]
            index = events[i].index
            t_hit = float(seg.t_events[i][0])
            if index >= problem.system.n_stop_events:  # a switch: its sample starts the next segment
                keep = ts < t_hit
                ts, ys = ts[keep], ys[:, keep]
            status, t, y[:] = rk.EVENT0 + index, t_hit, seg.y_events[i][0]
        elif seg.status == 0:
            status, t = rk.FINISHED, problem.t_end
            if ts.size:
                y[:] = ys[:, -1]
        else:
            self.message = seg.message
            status = FAILED
            if ts.size:
                t, y[:] = float(ts[-1]), ys[:, -1]
        samples[k:k + ts.size] = ys.T
        return status, t, h, k + ts.size

    def reason(self, status):
        return f"failed: {self.message}" if status == FAILED else rk.STATUS[status]

    def counters(self):
        """``rhs_calls`` (finite-difference Jacobian columns included), ``event_calls``, scipy's
        ``nfev``, ``njev`` and ``nlu`` summed over the segments, and ``warnings``."""
        return {"rhs_calls": self.rhs_calls, "event_calls": self.event_calls, **self.totals,
                "warnings": self.n_warnings}


#: numbalsoda's integrators: the Fortran LSODA (Petzold's stiff/non-stiff switching, as in
#: scipy) and a C++ DOP853.
NUMBALSODA_METHODS = ("lsoda", "dop853")
#: Samples per call of a numbalsoda integrator: the stops are read off the samples between calls.
NUMBALSODA_CHUNK_SAMPLES = 4096

_c_rhs = {}


@contextlib.contextmanager
def _quiet_stdout():
    """File descriptor 1 sent to /dev/null for the duration (compiled code writes there directly)."""
    sys.stdout.flush()
    saved, null = os.dup(1), os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        yield
    finally:
        ctypes.CDLL(None).fflush(None)  # what the C stdio buffered goes to /dev/null, not to the terminal later
        os.dup2(saved, 1)
        os.close(saved)
        os.close(null)


def numbalsoda_rhs(rhs, n, n_p):
    """``rhs(t, y, p, dydt)`` as a C function for numbalsoda, on scaled states, cached per ``rhs``.

    numbalsoda takes one absolute tolerance; the function integrates z = y / scale (``data`` =
    p, scale, a work vector of n and an RHS call counter), so the scalar atol = rtol in z is
    the per-component atol = rtol x scale in y, the same error test as the other steppers.
    """
    key = (rhs, n, n_p)
    if key not in _c_rhs:
        import numba
        from numbalsoda import lsoda_sig

        @numba.cfunc(lsoda_sig, error_model="numpy")
        def scaled(t, z_ptr, dz_ptr, data_ptr):
            z, dz = numba.carray(z_ptr, (n,)), numba.carray(dz_ptr, (n,))
            data = numba.carray(data_ptr, (n_p + 2 * n + 1,))
            p, scale, y = data[:n_p], data[n_p:n_p + n], data[n_p + n:n_p + 2 * n]
            for i in range(n):
                y[i] = z[i] * scale[i]
            rhs(t, y, p, dz)
            for i in range(n):
                dz[i] /= scale[i]
            data[n_p + 2 * n] += 1.0

        _c_rhs[key] = scaled
    return _c_rhs[key]


class NumbalsodaStepper:
    """numbalsoda's ``lsoda`` or ``dop853`` on the system's compiled right-hand side, called as a
    C function pointer (no Python per step).

    numbalsoda locates no events: it integrates the samples in calls of
    :data:`NUMBALSODA_CHUNK_SAMPLES`, and the run stops at the first sample past a stop event
    (theta_min), read off the samples after each call; a system with switching events (the
    exact friction law) is refused. ``atol`` is the problem's, per component, by scaling
    (:func:`numbalsoda_rhs`).

    Parameters
    ----------
    method : str
        ``lsoda`` or ``dop853`` (:data:`NUMBALSODA_METHODS`).
    max_steps : int, keyword-only
        numbalsoda's ``mxstep`` (LSODA: steps between two samples; DOP853: steps per call).
    wall_cap : float, keyword-only
        Wall time, s, after which a run stops as ``failed: over the wall cap`` (read between calls).

    Raises
    ------
    ImportError
        When numbalsoda is not installed (``pip install -e ".[bench]"``; it builds with gfortran).
    """

    def __init__(self, method="lsoda", *, max_steps=100_000, wall_cap=math.inf):
        import numbalsoda

        if method not in NUMBALSODA_METHODS:
            raise ValueError(f"method: {method!r} is not one of {NUMBALSODA_METHODS}")
        self.method, self.max_steps, self.wall_cap = method, int(max_steps), float(wall_cap)
        self.solve = getattr(numbalsoda, method)
        self.rhs_calls, self.calls, self.message, self.deadline = 0, 0, None, math.inf

    def _data(self, problem, p):
        scale = problem.atol / problem.rtol
        return np.concatenate([p, scale, np.zeros(problem.y0.size), [0.0]]), scale

    def _stops(self, problem, p):
        watched = problem.system.watched_events(p)
        if any(index >= problem.system.n_stop_events for index, _ in watched):
            raise ValueError("numbalsoda locates no events: a system with switching events (the exact friction "
                             "law) cannot be run; use the smooth law")
        return watched

    def prepare(self, problem):
        """Compile (or load) the C right-hand side and the integrator on two samples; the wall time, s."""
        tick = time.perf_counter()
        self.c_rhs = numbalsoda_rhs(problem.system.rhs, problem.y0.size, problem.p.size)
        data, scale = self._data(problem, problem.p)
        self.solve(self.c_rhs.address, problem.y0 / scale, np.array([0.0, problem.dt]), data=data,
                   rtol=problem.rtol, atol=problem.rtol, mxstep=self.max_steps)
        return time.perf_counter() - tick

    def begin(self):
        self.rhs_calls, self.calls, self.message = 0, 0, None
        self.deadline = time.perf_counter() + self.wall_cap

    def end(self):
        self.deadline = math.inf

    def advance(self, problem, t, y, h, p, k, samples):
        data, scale = self._data(problem, p)
        stops = self._stops(problem, p)
        z = y / scale
        while k < problem.n_samples:
            if time.perf_counter() > self.deadline:
                self.message = "over the wall cap"
                return FAILED, t, h, k
            stop = min(problem.n_samples, k + NUMBALSODA_CHUNK_SAMPLES)
            times = np.arange(k, stop) * problem.dt
            last = stop == problem.n_samples and problem.t_end > times[-1]  # the run ends between samples
            t_eval = np.concatenate([[t] if t < times[0] else [], times, [problem.t_end] if last else []])
            with _quiet_stdout():  # the Fortran and C++ codes print their warnings to stdout
                z_out, ok = self.solve(self.c_rhs.address, z, t_eval, data=data, rtol=problem.rtol,
                                       atol=problem.rtol, mxstep=self.max_steps)
            self.rhs_calls, self.calls = int(data[-1]), self.calls + 1
            if not ok:  # the rows past the failure are not filled: keep the calls before
                self.message = f"numbalsoda {self.method} failed (step size or step count)"
                return FAILED, t, h, k
            first = t_eval.size - (stop - k) - last
            ys = z_out[first:first + stop - k] * scale
            end = z_out[-1] * scale
            finite = np.all(np.isfinite(ys), axis=1)
            for j in range(ys.shape[0]):
                hit = next((index for index, g in stops if g(ys[j], p) < 0.0), None) if finite[j] else None
                if hit is not None or not finite[j]:  # the stop lies after the sample before
                    if j:
                        samples[k:k + j] = ys[:j]
                        t, y[:] = (k + j - 1) * problem.dt, ys[j - 1]
                    if hit is None:
                        self.message = "non-finite state"
                        return FAILED, t, h, k + j
                    return rk.EVENT0 + hit, t, h, k + j
            samples[k:stop] = ys
            t, y[:], k = t_eval[-1], end, stop
            z = end / scale
        return rk.FINISHED, problem.t_end, h, k

    def reason(self, status):
        return f"failed: {self.message}" if status == FAILED else rk.STATUS[status]

    def counters(self):
        """``rhs_calls`` (counted in the C function, Jacobian differences included) and ``calls`` of
        the integrator (each starts afresh: LSODA at order 1, in its non-stiff mode)."""
        return {"rhs_calls": self.rhs_calls, "calls": self.calls}
