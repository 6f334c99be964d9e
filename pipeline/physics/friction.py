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

Default width. The smooth law's distance from the exact one falls linearly with the width,
while the cost stops growing below ~1e-5 (the integrator switches to Rodas5P where theta'
sits in the knee). The default, 1e-7 rad/s, puts theta, phi', psi', w1 and Fz within ~1e-5
of the sgn limit on the paper's scene at about the cost of a width of 1e-5; the stress
study measures the convergence at every run (``euler-disk stress``, table in
``docs/benchmarks.md``). The exact law's stick count depends on the tolerance (its shortest
sticks come and go), so the smooth law is the better conditioned reference for w1 and Fz.
"""
import math

from .._numba_cache import kernel


SIGN_LAWS = ("smooth", "exact")
SMOOTH, EXACT = range(2)
DEFAULT_WIDTH = 1e-7  # rad/s
#: Default regularisation width of Coulomb contact's slip direction, m/s
#: (:func:`smooth_direction`; convergence measured in ``docs/model.md``, "Coulomb contact").
DEFAULT_SLIP_WIDTH = 1e-6
#: |x| / width from which tanh rounds to +-1 exactly (tanh(19.1) already does, in float64).
SATURATION = 20.0


@kernel
def smooth_sign(x, width):
    """tanh(x / width): sgn(x) regularised over ``width`` (same units as ``x``).

    Beyond :data:`SATURATION` widths tanh is +-1 to the last bit, so the call is skipped there
    (the rates sit far out on the flat part almost all the time).
    """
    z = x / width
    if abs(z) >= SATURATION:
        return math.copysign(1.0, z)
    return math.tanh(z)


@kernel
def smooth_direction(x, y, width):
    """tanh(|v| / width) / |v| of the plane vector v = (``x``, ``y``), 1/(units of v): times v, its
    unit direction regularised over ``width`` like sgn() (1 / width at v = 0). Rolling resistance
    opposes the rolling rate along it, Coulomb friction the slip velocity."""
    size = math.hypot(x, y)
    if size == 0.0:
        return 1.0 / width
    return smooth_sign(size, width) / size
