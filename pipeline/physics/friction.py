"""Treatment of sgn() in the dissipative moment of Eq. (11).

``smooth``: sgn(x) is replaced by tanh(x / width), a smooth law whose error against the
exact switch is confined to |x| of a few widths. The width (rad/s) is a per-scene option
(``friction: {sign: smooth, width: ...}``).

``exact``: sgn itself, integrated segment by segment (:mod:`pipeline.simulation`): while
a term slips its sign is a constant of the segment, and a zero crossing of its rate is a
located event. At a crossing of theta' the d1 term sticks (theta' held at 0) when the
moment needed to hold it is at most d1, and slips the other way otherwise; it leaves
stick when the needed moment reaches d1 (a Filippov sliding mode, without
regularisation). The d2 and d3 terms switch sign at their crossings.

Default width, from a convergence study on the paper's pseudosteady scene (16 s, stops at
theta = 1 deg at 15.23 s; rtol 1e-10) against the exact law at rtol 1e-13: max distance over
the run relative to each signal's peak. It falls linearly with the width; the cost does not
grow below 1e-5 because the integrator switches to Rodas5P where theta' sits in the knee:

====== ======== ======== ======== ======== ========  ======= ===============
width   theta    phi'     psi'     w1       Fz (*)    steps   RHS evaluations
====== ======== ======== ======== ======== ========  ======= ===============
1e-2    7.4e-3   3.4e-2   3.3e-2   9.1e-2   8.0e-2    3,327   5.0e4
1e-3    9.0e-4   6.0e-3   5.9e-3   4.8e-2   4.8e-2    5,371   9.2e4
1e-4    7.4e-5   6.3e-4   6.3e-4   1.2e-2   1.2e-2    11,236  1.7e5
1e-5    6.3e-6   8.8e-5   8.7e-5   1.1e-3   4.4e-3    14,024  2.2e5
1e-6    6.3e-7   1.2e-5   1.2e-5   1.2e-4   9.1e-4    13,271  2.1e5
1e-7    6.4e-8   1.5e-6   1.5e-6   1.3e-5   2.4e-5    12,805  2.1e5
1e-8    6.6e-9   1.9e-7   1.9e-7   1.4e-6   1.2e-5    13,278  2.2e5
1e-9    7.0e-10  2.3e-8   2.3e-8   1.5e-7   2.1e-5    15,133  2.8e5
====== ======== ======== ======== ======== ========  ======= ===============

(*) from t = 10 ms on: the exact law starts stuck (theta' = 0 held), the smooth law gets
there within a few 1/lambda (3.6e-2 over the whole run, at t = 0). In this study the
integrator still carried theta' itself, and below 1e-7 the Fz distance stopped falling at the
smooth run's own Fz error at rtol 1e-10 (7e-6: Fz moves with theta' / width where theta'
sticks). It now carries theta''s knee coordinate (:mod:`pipeline.physics.coordinates`): Fz's
own error at rtol 1e-10 is 5.7e-9, and the change from width 1e-8 to 1e-9 fell from 1.8e-5 to
3.2e-6 (``euler-disk stress``), at 16,304-20,772 steps for widths 1e-7 to 1e-9. The default
1e-7 rad/s puts theta, phi', psi', w1 and Fz within 3e-5 of the sgn limit at the cost of a
width of 1e-5.
"""
import math

import numba

SIGN_LAWS = ("smooth", "exact")
SMOOTH, EXACT = range(2)
DEFAULT_WIDTH = 1e-7  # rad/s
#: |x| / width from which tanh rounds to +-1 exactly (tanh(19.1) already does, in float64).
SATURATION = 20.0


@numba.njit(cache=True, inline="always")
def smooth_sign(x, width):
    """tanh(x / width): sgn(x) regularised over ``width`` (same units as ``x``).

    Beyond :data:`SATURATION` widths tanh is +-1 to the last bit, so the call is skipped there
    (the rates sit far out on the flat part almost all the time).
    """
    z = x / width
    if abs(z) >= SATURATION:
        return math.copysign(1.0, z)
    return math.tanh(z)
