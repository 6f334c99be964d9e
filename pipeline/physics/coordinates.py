"""Integration coordinates: the state the integrator carries, and the physical state.

With the smooth friction law the d1 moment is ``d1 tanh(theta' / w)``: across the knee,
|theta'| of a few widths w (1e-7 rad/s by default), it turns over from -d1 to d1. Where
theta' sticks in the knee the rates are stiff (theta'' relaxes at ~d1 / (I w), 1e8 1/s
on the paper's disk), theta' must be resolved to a fraction of w, and the reaction force
moves with theta' / w: Fz's error was 1e5 times the tolerance there. So the integrator
carries theta' as its *knee coordinate*

    u = theta' + c tanh(theta' / w),        du / dtheta' = 1 + (c / w) sech^2(theta' / w),

which is theta' shifted by -+c outside the knee and theta' stretched by c / w inside it:
the knee spans ~c in u instead of w in theta'. The stiffness there falls by the same
factor (to ~d1 / (I c), a few hundred 1/s), and an error in u is an error c / w times
smaller in theta'. The map is exact and monotone; only the state the integrator sees
changes, not the equations. ``c = KNEE_SPREAD sqrt(g / R)`` (the disk's rolling rate; the
parameter ``KNEE``); with the exact law, or d1 = 0, c = 0 and u is theta' itself.

The other friction rates (omega.a2, omega.a3) are combinations of several states; their
knees are handled by the Jacobian's difference increments instead
(:func:`pipeline.physics.dynamics.difference_limit`).
"""
import math

import numba
import numpy as np

from .friction import SATURATION, SMOOTH
from .parameters import KNEE, SIGN_WIDTH, THETADOT

#: c / sqrt(g / R): the knee's spread in u relative to the disk's rolling rate. Measured on the
#: paper's pseudosteady and nonsteady scenes (c = 0.003, 0.01, 0.03 rad/s, rtol 1e-8 to 1e-10):
#: all three reach a largest error of 1e-6 at 1.3-1.9x fewer RHS evaluations than theta' itself,
#: 0.01-0.03 best; 1e-2 gives c = 0.044 rad/s on the paper's disk.
KNEE_SPREAD = 1e-2


def knee_offset(sign_law, width, d1, g, radius):
    """c of the knee coordinate, rad/s: ``KNEE_SPREAD sqrt(g / R)`` with the smooth law and d1 > 0, else 0."""
    if sign_law != SMOOTH or not d1 > 0.0 or not width > 0.0:
        return 0.0
    return KNEE_SPREAD * math.sqrt(max(g, 0.0) / radius)


@numba.njit(cache=True)
def knee_stretch(thetadot, p):
    """du / dtheta' = 1 + (c / w) sech^2(theta' / w) at ``thetadot`` (rad/s); 1 without the knee."""
    c = p[KNEE]
    if c == 0.0:
        return 1.0
    z = thetadot / p[SIGN_WIDTH]
    if abs(z) >= SATURATION:
        return 1.0
    t = math.tanh(z)
    return 1.0 + (c / p[SIGN_WIDTH]) * (1.0 - t * t)


@numba.njit(cache=True)
def knee_rate(u, p):
    """theta' (rad/s) from its knee coordinate ``u``: the root of theta' + c tanh(theta' / w) = u.

    Outside the knee (|u| >= c + 20 w) tanh is +-1 to the last bit and theta' = u -+ c.
    Inside, Newton's method on x = theta' / w from ``max(v / (1 + k), v - k)`` (v = |u| / w,
    k = c / w), a point left of the root: x + k tanh(x) is increasing and concave for
    x >= 0, so the iterates rise monotonically to the root.
    """
    c = p[KNEE]
    if c == 0.0:
        return u
    w = p[SIGN_WIDTH]
    k = c / w
    v = abs(u) / w
    if v >= k + SATURATION:
        x = v - k
    else:
        x = max(v / (1.0 + k), v - k)
        for _ in range(100):
            t = math.tanh(x)
            step = (v - x - k * t) / (1.0 + k * (1.0 - t * t))
            x += step
            if not step > 4e-16 * x:
                break
    return math.copysign(x * w, u)


@numba.njit(cache=True)
def _rates_from_knee(Y, p):
    for i in range(Y.shape[0]):
        Y[i, THETADOT] = knee_rate(Y[i, THETADOT], p)


def to_integration(y, p):
    """The integrator's state for physical state(s) ``y`` (shape (11,) or (n, 11)): a copy
    whose theta' is replaced by its knee coordinate u."""
    z = np.array(y, dtype=float, order="C")
    if p[KNEE] > 0.0:
        rate = z[..., THETADOT]
        z[..., THETADOT] = rate + p[KNEE] * np.tanh(rate / p[SIGN_WIDTH])
    return z


def to_physical(z, p):
    """The physical state(s) for integrator state(s) ``z`` (shape (11,) or (n, 11)): a copy
    whose knee coordinate is replaced by theta' (:func:`knee_rate`)."""
    y = np.array(z, dtype=float, order="C")
    if p[KNEE] > 0.0:
        _rates_from_knee(y.reshape(-1, y.shape[-1]), p)  # a view of the C-ordered copy
    return y
