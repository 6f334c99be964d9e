"""The exact friction law, segment by segment: which sign each term of Eq. (11) has, and
whether theta' sticks.

Between events the signs are constants held in the parameter vector (``SLIP1..3``,
``STICK1``); the compiled kernels read them, and the functions here, called by the
simulation driver at an event, decide the next segment. They change ``p`` (and set theta'
to 0 when it sticks) in place.
"""
import math

from .coordinates import knee_rate, to_physical
from .dynamics import CATCH_WIDTHS, dynamics_at, holding_ratio as disk_holding_ratio, mechanical_energy
from .friction import EXACT
from .parameters import (
    CONTACT, COULOMB, D1, DISSIPATED, EXACT_STICK, MODEL, MU, PASSING, PHIDOT, PLATE, PSIDOT, SIGN_LAW, SLIP1,
    SLIP_WIDTH, SLIP_X, SLIP_Y, STICK1, STUCK, THETA, THETADOT,
)
from .plate import plate_holding_ratio

#: Friction terms of Eq. (11) the switches number 0-2; Coulomb contact's switches follow
#: (:func:`pipeline.physics.dynamics.contact_switch`).
FRICTION_TERMS = 3


def holding_ratio(y, p):
    """The d1 moment that holds a sticking theta' over d1, of the disk or the plate model."""
    return plate_holding_ratio(y, p) if p[MODEL] == PLATE else disk_holding_ratio(y, p)


def _rates(y):
    st, ct = math.sin(y[THETA]), math.cos(y[THETA])
    return y[THETADOT], -y[PSIDOT] * st, y[PHIDOT] + y[PSIDOT] * ct


def _stick_or_slip(y, p):
    """theta' is at 0: stick when d1 can hold it, else slip the way the needed moment points."""
    y[THETADOT] = 0.0
    p[STICK1] = 1.0
    hold = holding_ratio(y, p)
    if abs(hold) > 1.0:
        p[STICK1] = 0.0
        p[SLIP1] = math.copysign(1.0, hold)


def start(y, p):
    """Signs of the first segment from the initial rates (theta' = 0 and d1 > 0: the stick test),
    and under Coulomb contact's exact stick whether P starts stuck."""
    if p[CONTACT] == COULOMB and p[EXACT_STICK] == 1.0:
        p[STUCK] = 1.0 if y[SLIP_X] == y[SLIP_Y] == 0.0 and _holds(y, p) else 0.0
        p[PASSING] = 1.0 if p[STUCK] == 0.0 and _slip_speed(y) < 2.0 * CATCH_WIDTHS * p[SLIP_WIDTH] else 0.0
    if p[SIGN_LAW] != EXACT:
        return
    p[STICK1] = 0.0
    for i, rate in enumerate(_rates(y)):
        p[SLIP1 + i] = math.copysign(1.0, rate) if rate != 0.0 else 1.0
    if p[D1] > 0.0 and y[THETADOT] == 0.0:
        _stick_or_slip(y, p)


def switch(term, y, p):
    """Next segment after the event of friction term ``term`` (0: d1 about a1, 1: a2, 2: a3), or of
    Coulomb contact's switch ``term - FRICTION_TERMS`` (:func:`contact_switch`).

    Returns ``"stick"``, ``"slip"`` or ``"flip"`` (what the term does next), or the contact's kind.
    """
    if term >= FRICTION_TERMS:
        return contact_switch(term - FRICTION_TERMS, y, p)
    if term == 0:
        if p[STICK1] == 1.0:  # the needed moment reached d1: slip the way it points
            hold = holding_ratio(y, p)
            p[STICK1] = 0.0
            p[SLIP1] = math.copysign(1.0, hold)
            return "slip"
        _stick_or_slip(y, p)
        return "stick" if p[STICK1] == 1.0 else "slip"
    p[SLIP1 + term] = -p[SLIP1 + term]
    return "flip"


def _slip_speed(y):
    return math.hypot(y[SLIP_X], y[SLIP_Y])


def _holds(y, p):
    """Whether the rolling law's reaction at integrator state ``y`` lies inside the friction cone."""
    stuck = p.copy()
    stuck[STUCK] = 1.0
    _, _, force, _, _, _ = dynamics_at(y, knee_rate(y[THETADOT], p), stuck)
    return force[2] > 0.0 and math.hypot(force[0], force[1]) <= p[MU] * force[2]


def contact_switch(switch, y, p):
    """Coulomb contact's exact stick, after its switch ``switch`` (0: the cone reached while stuck,
    1: the slip caught in the knee, 2: a passing slip out of the knee); changes ``p`` and ``y`` in place.

    Returns ``"contact_slide"`` (P slides, from a slip of 0), ``"contact_stick"`` (the caught slip,
    at most CATCH_WIDTHS widths, is set to 0 and the rolling law holds P: the kinetic energy that
    removes is added to the dissipated work, so the budget stays closed) or ``"contact_pass"`` (the
    rolling reaction lies outside the cone: the slip passes through the knee; and ``"contact_rearm"``
    once it has left it).
    """
    if switch == 0:
        p[STUCK], p[PASSING] = 0.0, 1.0
        return "contact_slide"
    if switch == 2:
        p[PASSING] = 0.0
        return "contact_rearm"
    slid = y.copy()
    y[SLIP_X] = y[SLIP_Y] = 0.0
    if not _holds(y, p):
        y[SLIP_X], y[SLIP_Y] = slid[SLIP_X], slid[SLIP_Y]
        p[PASSING] = 1.0
        return "contact_pass"
    before = mechanical_energy(to_physical(slid, p), p)
    p[STUCK] = 1.0
    y[DISSIPATED] += before - mechanical_energy(to_physical(y, p), p)
    return "contact_stick"
