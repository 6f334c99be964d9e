"""A whirr too faint for frames: the finite-time chirp that collects the most salience.

Below about -10 dB of full-band SNR no single frame hears the whirr (:mod:`.pitch`), but the
whole of it still stands out: a rising tone follows ``f = A (t0 - t)^-n`` for seconds, and the
harmonic-sum salience (:func:`pipeline.analysis.pitch.salience_map`, in robust standard
deviations per frame) summed along that path grows with its length while noise's does not.
:func:`chirp_search` scans (t0, n) on a grid and, for each, every A (a shift of the path along
the log-frequency grid), keeping the contiguous stretch of frames with the largest sum of
``z - CHIRP_PENALTY`` (Kadane's maximum subarray: frames the tone does not hold, before it
starts and after it stops, fall out); the best path is then refined on a finer grid.

Noise too has a best path. Its control is the same search on the frames in reverse order,
where the rising whirr falls and matches no rising path, but the noise, the room and the
clicks are the same: a whirr is heard where the forward score is :data:`CHIRP_RATIO` times the
reversed one. In white, pink and brown noise alone the ratio stayed within 0.66-1.56 (12
files); a whirr at -20 dB scored 3.6-4.5, at -22 dB 1.8-2.1, at -25 dB nothing.
"""
import math

import numpy as np

from .._numba_cache import kernel
from .pitch import GRID_CENTS, salience_map, standardized

#: What a frame's salience (robust sigma) must exceed to lengthen a path's stretch.
CHIRP_PENALTY = 1.0
#: The forward score over the reversed one from which a whirr is heard.
CHIRP_RATIO = 2.5
#: The coarse grid: t0 from 1 s after the first frame to 5 s past the last, step (s; or the
#: span over MAX_T0, whichever is longer); n, step. The salience's frames are at most MAX_FRAMES.
T0_STEP_S, T0_BEYOND_S, N_RANGE, N_STEP, MAX_T0, MAX_FRAMES = 0.2, 5.0, (0.1, 1.6), 0.1, 80, 800
#: The fine grid about the best coarse path: half-widths and steps of t0 (s) and n, and of the shift (grid steps).
T0_FINE, N_FINE, SHIFT_FINE = (0.2, 0.02), (0.1, 0.01), 40


@kernel
def best_path(z, t, t0s, ns, steps_per_octave, penalty, shift_lo, shift_hi):
    """The best stretch over the paths ``f = A (t0 - t)^-n`` of the standardized salience ``z``.

    Parameters
    ----------
    z : ndarray, shape (n_candidates, n_frames)
        Salience in robust sigma (float64), candidates ``steps_per_octave`` per octave.
    t : ndarray, shape (n_frames,)
        Frame centres, s.
    t0s, ns : ndarray
        The grid of t0 (s) and n.
    steps_per_octave, penalty : float
        The candidates' spacing and :data:`CHIRP_PENALTY`.
    shift_lo, shift_hi : int
        The shifts of the path (log A, in candidate steps) searched, from ``shift_lo`` to before ``shift_hi``.

    Returns
    -------
    score : float
        The stretch's sum of ``z - penalty``.
    where : tuple of 5 ints
        Indices of t0 and n, the shift, the stretch's first and last frame.
    """
    n_candidates, n_frames = z.shape
    best, where = -1e300, (0, 0, 0, 0, 0)
    base = np.empty(n_frames)
    for a in range(t0s.size):
        for b in range(ns.size):
            low, high = np.inf, -np.inf
            for j in range(n_frames):
                ahead = t0s[a] - t[j]
                base[j] = -ns[b] * math.log2(ahead) * steps_per_octave if ahead > 1e-3 else np.nan
                if ahead > 1e-3:
                    low, high = min(low, base[j]), max(high, base[j])
            if not low <= high:
                continue
            # only the shifts that put some frame on the grid
            for shift in range(max(shift_lo, int(-high) - 1), min(shift_hi, int(n_candidates - low) + 1)):
                run, start = 0.0, 0
                for j in range(n_frames):
                    g = base[j] + shift
                    if not 0.0 <= g < n_candidates - 0.5:    # past t0 (NaN), or off the grid
                        run, start = 0.0, j + 1
                        continue
                    if run <= 0.0:
                        run, start = 0.0, j
                    run += z[int(g + 0.5), j] - penalty
                    if run > best:
                        best, where = run, (a, b, shift, start, j)
    return best, where


def _search(z, t, steps_per_octave):
    """The best path on the coarse grid, refined on the fine one: ``(score, t0, n, shift, start, stop)``."""
    span = t[-1] + T0_BEYOND_S - (t[0] + 1.0)
    t0s = np.arange(t[0] + 1.0, t[-1] + T0_BEYOND_S, max(T0_STEP_S, span / MAX_T0))
    ns = np.arange(N_RANGE[0], N_RANGE[1] + 1e-9, N_STEP)
    size = z.shape[0]
    _, (a, b, shift, _, _) = best_path(z, t, t0s, ns, steps_per_octave, CHIRP_PENALTY, -3 * size, 3 * size)
    fine_t0 = t0s[a] + np.arange(-T0_FINE[0], T0_FINE[0] + 1e-9, T0_FINE[1])
    fine_n = ns[b] + np.arange(-N_FINE[0], N_FINE[0] + 1e-9, N_FINE[1])
    fine_t0, fine_n = fine_t0[fine_t0 > t[0]], fine_n[fine_n > 0.0]
    score, (a, b, shift, start, stop) = best_path(z, t, fine_t0, fine_n, steps_per_octave, CHIRP_PENALTY,
                                                  shift - SHIFT_FINE, shift + SHIFT_FINE)
    return score, float(fine_t0[a]), float(fine_n[b]), shift, start, stop


def chirp_search(x, sr, *, fmin, fmax, frame_s, hop_s):
    """The finite-time chirp that collects the most salience, and whether it is a whirr.

    The parameters are :func:`pipeline.analysis.pitch.salience_map`'s (its hop at least the file
    over :data:`MAX_FRAMES`).

    Returns
    -------
    dict
        ``heard`` (the forward score is :data:`CHIRP_RATIO` times the reversed one or more),
        ``score``, ``control_score``, ``ratio``, the path's ``n``, ``t0`` (s), ``A`` (Hz s^n) and its
        stretch ``start_s``, ``stop_s``, and ``path``: its frames ``(t, f)`` (s, Hz) over the stretch.
    """
    hop_s = max(hop_s, x.size / sr / MAX_FRAMES)
    t, grid, salience = salience_map(x, sr, fmin=fmin, fmax=fmax, frame_s=frame_s, hop_s=hop_s)
    z = standardized(salience).astype(np.float64)
    steps_per_octave = 1200.0 / GRID_CENTS
    score, t0, n, shift, start, stop = _search(z, t, steps_per_octave)
    control = _search(np.ascontiguousarray(z[:, ::-1]), t, steps_per_octave)[0]
    frames = t[start:stop + 1]
    log2_a = math.log2(grid[0]) + shift / steps_per_octave      # f = A (t0 - t)^-n with the grid's origin
    f = 2.0 ** (log2_a - n * np.log2(t0 - frames))
    ratio = score / control if control > 0 else math.inf
    return {"heard": bool(ratio >= CHIRP_RATIO), "score": float(score), "control_score": float(control),
            "ratio": float(ratio), "n": n, "t0": t0, "A": float(2.0 ** log2_a), "start_s": float(frames[0]),
            "stop_s": float(frames[-1]), "path": (frames, f)}
