"""Integration coordinates: the state the integrator carries, and the physical state.

With the smooth friction law the d1 moment is ``d1 tanh(theta' / w)``: across the knee,
|theta'| of a few widths w (1e-7 rad/s by default), it turns over from -d1 to d1. Where
theta' sticks in the knee the rates are stiff (theta'' relaxes at ~d1 / (I w), 1e8 1/s
on the paper's disk), theta' must be resolved to a fraction of w, and the reaction force
moves with theta' / w: carried as theta' itself, Fz's error is ~1e5 times the tolerance
there. So the integrator carries theta' as its *knee coordinate*

    u = theta' + c tanh(theta' / w),        du / dtheta' = 1 + (c / w) sech^2(theta' / w),

which is theta' shifted by -+c outside the knee and theta' stretched by c / w inside it:
the knee spans ~c in u instead of w in theta'. The stiffness is unchanged (an eigenvalue does
not depend on the coordinates), but over a Rosenbrock step the d1 term is nearly linear in u
where in theta' it bends across the knee within the step, and an error in u is an error
c / w times smaller in theta'. The map is exact and monotone; only the state the integrator
sees changes, not the equations (what it buys in accuracy: ``docs/numerics.md``).
``c = KNEE_SPREAD sqrt(g / R)`` (the disk's rolling rate; the parameter ``KNEE``); with the exact law,
or d1 = 0, c = 0 and u is theta' itself.

The other friction rates (omega.a2, omega.a3) are combinations of several states; their
knees are handled by the Jacobian's difference increments instead
(:func:`pipeline.physics.dynamics.difference_limit`).
"""
import math

import numpy as np

from .._numba_cache import kernel
from .friction import SATURATION, SMOOTH
from .parameters import KNEE, SIGN_WIDTH, THETADOT

#: c / sqrt(g / R): the knee's spread in u relative to the disk's rolling rate (0.044 rad/s on the
#: paper's disk). Spreads of 0.3-3 % of the rate all need fewer RHS evaluations than theta' itself
#: at matched error on the paper's scenes, 1-3 % the fewest.
KNEE_SPREAD = 1e-2
#: A knee is sharp when c / w exceeds this (the paper's disk: 4.4e5 at the default width; 0.44 at
#: a width of 0.1), and its zone (:func:`knee_zone`) ends where du / dtheta' - 1 falls to ZONE_STRETCH.
SHARP_KNEE, ZONE_STRETCH = 1e3, 1e-3
#: Cap on :func:`knee_rate`'s iterations, a guarantee of termination (at most ~18 are used).
KNEE_ITERATIONS = 64


def knee_offset(sign_law, width, d1, g, radius):
    """c of the knee coordinate, rad/s: ``KNEE_SPREAD sqrt(g / R)`` with the smooth law and d1 > 0, else 0."""
    if sign_law != SMOOTH or not d1 > 0.0 or not width > 0.0:
        return 0.0
    return KNEE_SPREAD * math.sqrt(max(g, 0.0) / radius)


@kernel
def knee_stretch(u, thetadot, p):
    """du / dtheta' = 1 + (c / w) sech^2(theta' / w) at ``thetadot`` = :func:`knee_rate` (``u``), rad/s.

    tanh(theta' / w) is (u - theta') / c there (to rounding: ~4 eps c / w relative at the knee's
    edge, against ~eps c / w for tanh itself), so no tanh is evaluated; 1 without the knee.
    """
    c = p[KNEE]
    if c == 0.0 or abs(thetadot) >= SATURATION * p[SIGN_WIDTH]:
        return 1.0
    t = (u - thetadot) / c
    return 1.0 + (c / p[SIGN_WIDTH]) * (1.0 - t * t)


@kernel
def knee_rate(u, p):
    """theta' (rad/s) from its knee coordinate ``u``: the root of theta' + c tanh(theta' / w) = u.

    In x = |theta'| / w, v = |u| / w, k = c / w the root of f(x) = x + k tanh(x) - v lies
    between ``x_slip = max(v - k, v / (1 + k))`` (f <= 0: tanh x <= min(1, x)) and, for
    v < k, ``x_knee = atanh(v / k)`` (f = x_knee >= 0). Deep in the knee (f' = 1 + k sech^2 > 2
    at x_knee) one Halley step from x_knee, where f, f', f'' come without a tanh, is within
    ~(k sech^2)^-3 of the root; elsewhere Newton's method starts from x_slip, held inside the
    bracket by bisection. f is concave and |f'' / 2 f'| <= 1, so once a Newton step is below
    1e-9 x the next iterate is off by at most 1e-18 x^2, and x < 20 here: it is exact to
    rounding and is returned without another tanh. One tanh per call deep in the knee, up to
    ~18 at its edge (x ~ 7). Beyond the knee (v >= k + 20) tanh is +-1 to the last bit and
    x = v - k (to u's rounding).
    """
    c = p[KNEE]
    if c == 0.0:
        return u
    w = p[SIGN_WIDTH]
    k = c / w
    v = abs(u) / w
    if v >= k + SATURATION:
        return math.copysign((v - k) * w, u)
    lo = max(v - k, v / (1.0 + k))
    hi = v
    t = v / k
    sech2 = 1.0 - t * t
    if v < k and k * sech2 > 1.0:
        hi = math.atanh(t)
        df = 1.0 + k * sech2
        ddf = -2.0 * k * sech2 * t
        x = hi - 2.0 * hi * df / (2.0 * df * df - hi * ddf)
        if not lo <= x <= hi:
            x = 0.5 * (lo + hi)
    else:
        x = lo
    for _ in range(KNEE_ITERATIONS):
        t = math.tanh(x)
        fx = x + k * t - v
        if abs(fx) <= 4e-16 * v:  # f is exact to its rounding: theta' to eps |u| / (du/dtheta')
            break
        if fx < 0.0:
            lo = x
        else:
            hi = x
        step = fx / (1.0 + k * (1.0 - t * t))
        x_new = x - step
        if abs(step) <= 1e-9 * x_new:
            x = x_new
            break
        x = x_new if lo <= x_new <= hi else 0.5 * (lo + hi)
    return math.copysign(x * w, u)


@kernel
def knee_zone(y, p):
    """Where the integrator state ``y`` is against theta''s knee: -1 or 1 on its flanks (the sign
    of theta'), 0 within it, where u's rate is stretched by more than ``ZONE_STRETCH``
    ((c / w) sech^2(theta' / w) > ZONE_STRETCH: |theta'| < w acosh(sqrt(c / (w ZONE_STRETCH))),
    11 widths on the paper's disk, 12 on a coin); 1 everywhere for a knee no sharper than
    ``SHARP_KNEE`` (c / w below it: the stretch bends over several widths, which explicit steps
    resolve) or without a knee coordinate.

    Within a sharp knee u's rate is stretched by up to c / w (3e6 on a coin) and bends over a
    fraction of a width: an explicit stage that lands there while the step's ends lie outside gets
    a rate the step's other stages do not see, and theta' slips through the knee in a time far
    shorter than a step (~w / |theta''|) while u moves by 2c. The loop treats such steps apart
    (``switch_zone`` of :mod:`pipeline.integrate.rk`).
    """
    c = p[KNEE]
    w = p[SIGN_WIDTH]
    if c <= SHARP_KNEE * w:
        return 1.0
    u = y[THETADOT]
    if abs(u) >= c + SATURATION * w:  # beyond every zone's edge (where the rates spend their time)
        return math.copysign(1.0, u)
    ratio = c / (w * ZONE_STRETCH)
    edge = w * math.acosh(math.sqrt(ratio)) + c * math.sqrt(1.0 - 1.0 / ratio)  # u where the stretch is ZONE_STRETCH
    if abs(u) < edge:
        return 0.0
    return math.copysign(1.0, u)


@kernel
def _rates_from_knee(Y, p):
    for i in range(Y.shape[0]):
        Y[i, THETADOT] = knee_rate(Y[i, THETADOT], p)


def to_integration(y, p):
    """The integrator's state for physical state(s) ``y`` (shape (n_state,) or (n, n_state)): a copy
    whose theta' is replaced by its knee coordinate u."""
    z = np.array(y, dtype=float, order="C")
    if p[KNEE] > 0.0:
        rate = z[..., THETADOT]
        z[..., THETADOT] = rate + p[KNEE] * np.tanh(rate / p[SIGN_WIDTH])
    return z


def to_physical(z, p):
    """The physical state(s) for integrator state(s) ``z`` (shape (n_state,) or (n, n_state)): a copy
    whose knee coordinate is replaced by theta' (:func:`knee_rate`)."""
    y = np.array(z, dtype=float, order="C")
    if p[KNEE] > 0.0:
        _rates_from_knee(y.reshape(-1, y.shape[-1]), p)  # a view of the C-ordered copy
    return y
