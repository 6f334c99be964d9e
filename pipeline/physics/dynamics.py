"""Equations of motion of the deformable Euler disk in independent speeds.

The Lagrangian of Eqs. (5)-(7) (g restored in Eq. 6) is written as

    T = m/2 |v_G|^2 + m/24 |h'|^2 + 1/2 omega . I omega,
    V = m g (z1 + w1 cos(theta) / 2) + K_w w1^2 / 2,

with ``h = w1 n`` (bending displacement of the centre), ``v_G = r1' + h'/2`` the
velocity of the mass centre (the shape function averages to 1/2, its square to
1/3) and ``I = m R^2/4 (1 + n n^T)`` the thin disk's inertia about r1. Eq. (5) is
exactly this sum: ``m/2|r1'|^2 + m/2 r1'.h' + m/6|h'|^2``.

Rolling makes the contact point P a material point at rest, so ``r1' = rho x omega``
and the independent speeds are ``u = (phi', theta', psi', w1')``. Projecting
Lagrange's equations (13)-(19) on the admissible motions (Kane's form, equivalent
to eliminating the multipliers) gives a 4x4 symmetric positive-definite system

    M(q) u' = Q(q, u) - (inertia terms at u' = 0),

in which only phi'' with psi'' and theta'' with w1'' are coupled (written out in closed form
in :func:`dynamics_at`); the multipliers of (13)-(15), the reaction force on the disk at P, follow
from the centre-of-mass balance ``F = m a_G + m g e_z`` (newtons).

Under Coulomb contact (``p[CONTACT] == COULOMB``) P keeps to the floor (z_P = 0, Fz its
multiplier) but may slide: its material velocity s (horizontal) joins the speeds,
``r1' = rho x omega + s``, the horizontal reaction is the law's ``-mu Fz s / |s|`` (regularised
over a width of slip speed, so that the stuck contact is a stiff limit of the sliding one), and
the two more rows are Newton's ``m a_G . a_i = F . a_i``. The slip's work ``F . s`` joins the
dissipated power.
"""
import math

import numpy as np

from .._numba_cache import kernel
from .coordinates import knee_rate, knee_stretch
from .friction import EXACT, smooth_direction, smooth_sign
from .kinematics import add, angular_velocity, cross, dot, frame, scale
from .parameters import (
    AIR, CONTACT, COULOMB, D1, D2, D3, DAMPING, DISSIPATED, FLEXIBLE, GRAVITY, KNEE, MASS, MODEL, MU, MU_KINETIC, PHI, PHIDOT,
    PASSING, PSI, PSIDOT, QUASISTATIC, RADIUS, ROLLING, SIGN_LAW, SIGN_WIDTH, SLIP1, SLIP2, SLIP3, SLIP_WIDTH, SLIP_X,
    SLIP_Y, STICK1, STIFFNESS, STUCK, EXACT_STICK, THETA, THETA_MIN, THETADOT, W1, W1DOT, X1, Y1,
)
from .resistance import air_layer_damping


@kernel
def motion(y, p):
    """Accelerations, centre velocity, reaction force and dissipated power at state ``y``.

    See :func:`dynamics` (this is its first four results).
    """
    udot, velocity, force, power, _, _ = dynamics(y, p)
    return udot, velocity, force, power


def sticking_slip(y, p):
    """The slip (m/s, floor frame) at which Coulomb contact's regularised force equals the rolling
    contact's reaction at state ``y``: the stuck contact's state, so that a start that does not
    slide begins without a transient (its slip relaxes within ~width / (mu g), but from 0 the
    friction force would start at 0). (0, 0) where the reaction lies outside the cone
    |F_t| < mu Fz: there the start slides from rest.
    """
    rolling = p.copy()
    rolling[CONTACT] = 0.0
    _, _, force, _, _, _ = dynamics(y, rolling)
    tangential = math.hypot(force[0], force[1])
    ratio = tangential / (p[MU_KINETIC] * force[2]) if force[2] > 0.0 else np.inf
    if not ratio < 1.0 or tangential == 0.0:
        return 0.0, 0.0
    size = p[SLIP_WIDTH] * math.atanh(ratio) / tangential  # the slip opposes the force
    return -size * force[0], -size * force[1]


@kernel
def holding_ratio(y, p):
    """Exact friction law, theta' sticking: the d1 moment needed to hold it, over d1 (0 otherwise)."""
    return dynamics(y, p)[4]


@kernel
def dynamics(y, p):
    """Accelerations, centre velocity, reaction force, dissipated power and the d1 holding ratio.

    Parameters
    ----------
    y : ndarray, shape (11,) or (13,) (Coulomb contact)
        Physical state, laid out as in :mod:`pipeline.physics.parameters` (SI units, rad).
    p : ndarray, shape (N_PARAMS,)
        Parameter vector.

    Returns
    -------
    See :func:`dynamics_at`.
    """
    return dynamics_at(y, y[THETADOT], p)


@kernel
def dynamics_at(y, thetadot, p):
    """:func:`dynamics` with theta' given apart from the state.

    Parameters
    ----------
    y : ndarray, shape (11,) or (13,) (Coulomb contact)
        State; its THETADOT slot is not read (the integrator keeps theta''s knee
        coordinate there, :mod:`.coordinates`).
    thetadot : float
        theta', rad/s.
    p : ndarray, shape (N_PARAMS,)
        Parameter vector.

    Returns
    -------
    udot : tuple of 4 floats
        (phi'', theta'', psi'' in rad/s^2, w1'' in m/s^2).
    velocity : tuple of 3 floats
        Velocity of the reference centre r1', m/s.
    force : tuple of 3 floats
        Reaction force on the disk at P, (Fx, Fy, Fz), N.
    power : float
        Power dissipated by the friction moments, rolling resistance, the air layer, structural
        damping and the contact's sliding, W (>= 0 while Fz >= 0).
    hold : float
        With the exact friction law while theta' sticks (``p[STICK1] == 1``): the moment about
        a1 that holds theta'' = 0, over d1 (stick lasts while |hold| <= 1); else 0.
    slip_rate : tuple of 2 floats
        d/dt of the slip (SLIP_X, SLIP_Y), m/s^2, floor frame (0, 0 under the rolling law).

    Notes
    -----
    The Kane form of the module docstring, written out in the frame turned back by phi
    (a1 = e_x, a2 = e_y, n = (0, -sin theta, cos theta)): nothing but the last rotation of
    r1' and F depends on phi, and there the generalized mass matrix couples only phi'' with
    psi'' and theta'' with w1'' (block diagonal once ordered (phi, psi | theta, w1)): two 2 x 2
    solves (while theta' sticks, theta'' = 0 and w1'' follows from its own row); the entries
    and loads, per unit mass, were reduced with sympy (sin^2 + cos^2 = 1). Coulomb contact adds
    a slip row to each block (G's acceleration along a1 to the first, along a2 to the second),
    eliminated in closed form; where phi', psi' met G's horizontal inertia they now meet only
    its rotational inertia about G.
    ``tests/derivation.py`` derives the same motion independently, from the paper's
    energies with the constraint multipliers.
    """
    m, r, g, k_w, beta = p[MASS], p[RADIUS], p[GRAVITY], p[STIFFNESS], p[DAMPING]
    exact = p[SIGN_LAW] == EXACT
    stick = exact and p[STICK1] == 1.0
    flexible = p[MODEL] == FLEXIBLE
    w1 = y[W1] if flexible else 0.0
    dw = y[W1DOT] if flexible else 0.0
    dphi, dth, dpsi = y[PHIDOT], thetadot, y[PSIDOT]
    st, ct = math.sin(y[THETA]), math.cos(y[THETA])
    rr = r * r
    dyg, dzg = centre_arm_rate(r, st, ct, w1)

    # Dissipative moment (Eq. 11) on the rates omega.a1, omega.a2, omega.a3, the air layer's and rolling
    # resistance's lever arm over |omega_t| (its moment, delta Fz along omega_t, waits for Fz).
    om1, om2, om3 = dth, -dpsi * st, dphi + dpsi * ct
    s1, s2, s3, lever = dissipative_moment(om1, om2, om3, st, p, stick)

    # Generalized mass per unit mass (in metres squared; metres for the w1 coupling, 1 for w1
    # itself) and loads per unit mass (generalized force minus the inertia forces at u' = 0).
    m00 = 0.25 * rr * (5.0 * ct * ct + 1.0) - r * ct * st * w1 + st * st * w1 * w1 / 3.0
    m20 = 0.5 * r * (3.0 * r * ct - st * w1)
    m22 = 1.5 * rr
    m11 = 1.25 * rr + w1 * w1 / 3.0
    m31 = 0.5 * r
    m33 = 1.0 / 3.0
    l1 = (dphi * dphi * (ct * st * w1 * w1 / 3.0 - 1.25 * rr * ct * st - r * w1 * (ct * ct - 0.5))
          - dphi * dpsi * (1.5 * rr * st + 0.5 * r * ct * w1) - 2.0 / 3.0 * dth * dw * w1
          - g * dzg - s1 / m)
    if flexible:
        l3 = (dphi * dphi * (st * st * w1 / 3.0 - 0.5 * r * ct * st) - 0.5 * r * st * dphi * dpsi
              + dth * dth * w1 / 3.0 - 0.5 * g * ct - (beta * dw + k_w * w1) / m)
    else:  # the rigid disk: w1'' = 0 decouples from the three rotations
        m31, m33, l3 = 0.0, 1.0, 0.0

    # Coulomb contact: the slip s = (s1, s2) of the material point at P (turned frame) is free,
    # r1' = rho x omega + s; its rows are Newton's m a_G . a_i = F_i with F = -mu Fz s / |s|
    # (regularised), and a_G gains (sigma1, sigma2), the slip's rate in the floor frame (turned
    # components), which the rolling rows see through G's partial velocities: (cx0, cx2) of
    # phi', psi' along a1 and (cy1, cy3) of theta', w1' along a2 (0 under the rolling law, where
    # the slip rows are absent). Eliminating sigma leaves the same two blocks.
    sphi, cphi = math.sin(y[PHI]), math.cos(y[PHI])
    coulomb = p[CONTACT] == COULOMB and p[STUCK] != 1.0  # stuck under the exact switch: the rolling law
    if coulomb:
        sl1 = cphi * y[SLIP_X] + sphi * y[SLIP_Y]
        sl2 = cphi * y[SLIP_Y] - sphi * y[SLIP_X]
        grip = -p[MU_KINETIC] * smooth_direction(sl1, sl2, p[SLIP_WIDTH])
        c1, c2 = grip * sl1, grip * sl2  # the horizontal reaction per newton of Fz
        cx0, cx2, cy1 = -dzg, -r, dyg
        cy3 = -0.5 * st if flexible else 0.0
    else:
        sl1 = sl2 = c1 = c2 = cx0 = cx2 = cy1 = cy3 = 0.0
    ax0 = dphi * (2.0 * r * st * dth + ct * dth * w1 + st * dw)  # a_G . a1 and a_G . a2 at u' = sigma = 0
    ay0 = -(dphi * dphi + dth * dth) * dzg - r * dphi * dpsi - ct * dth * dw

    # The theta row first: Fz depends on theta'' and w1'' alone, and the loads that scale with Fz
    # (rolling resistance's moment about a1, lever * Fz * om1, and Coulomb's F2) feed back into
    # them linearly: x + y Fz / m, with Fz solved in closed form.
    k1 = lever * om1
    q1, q3 = l1 + cy1 * ay0, l3 + cy3 * ay0      # loads at Fz = 0...
    e1, e3 = -k1 - cy1 * c2, -cy3 * c2            # ...and per unit Fz / m
    b11, b13, b33 = m11 - cy1 * cy1, m31 - cy1 * cy3, m33 - cy3 * cy3
    if stick:  # theta'' = 0: the theta row decouples, d1 supplies what it takes
        x1, x3 = 0.0, q3 / b33
        y1, y3 = 0.0, e3 / b33
    else:
        det_b = b11 * b33 - b13 * b13
        x1, x3 = (b33 * q1 - b13 * q3) / det_b, (b11 * q3 - b13 * q1) / det_b
        y1, y3 = (b33 * e1 - b13 * e3) / det_b, (b11 * e3 - b13 * e1) / det_b
    fz = vertical_reaction(m, g, st, ct, dyg, dzg, dth, dw, x1, x3)
    load = 0.0  # Fz / m where loads scale with it
    if fz > 0.0 and (lever != 0.0 or coulomb):  # no load, no resistance (Fz <= 0 ends the run as lift-off)
        fz /= 1.0 - (dzg * y1 + 0.5 * ct * y3)
        load = fz / m
        s1 += k1 * fz
        s2 += lever * om2 * fz
    else:
        c1 = c2 = 0.0
    ddth, ddw = x1 + y1 * load, x3 + y3 * load
    hold = m * (q1 + e1 * load - b13 * ddw) / p[D1] if stick else 0.0
    power = s1 * om1 + s2 * om2 + s3 * om3 + beta * dw * dw - fz * (c1 * sl1 + c2 * sl2)

    l0 = (dth * (0.5 * rr * st * dpsi + dphi * (2.5 * rr * ct * st + r * w1 * (2.0 * ct * ct - 1.0)
                                                 - 2.0 / 3.0 * ct * st * w1 * w1))
          + dphi * dw * st * (r * ct - 2.0 / 3.0 * st * w1) - s3 / m)
    l2 = dphi * (dth * (2.5 * rr * st + r * ct * w1) + r * st * dw) + (s2 * st - s3 * ct) / m
    if coulomb:  # sigma1 = F1 / m - ax0 - cx0 phi'' - cx2 psi'' eliminated: the rotational inertia about G
        rest = c1 * fz / m - ax0
        l0 -= cx0 * rest
        l2 -= cx2 * rest
        m00, m20, m22 = 0.25 * rr * (ct * ct + 1.0) + st * st * w1 * w1 / 12.0, 0.5 * rr * ct, 0.5 * rr
        det_a = rr * st * st * (0.125 * rr + w1 * w1 / 24.0)
    else:
        det_a = rr * st * st * (0.375 * rr + 0.25 * w1 * w1)  # m00 m22 - m20^2, without the cancellation
    ddphi = (m22 * l0 - m20 * l2) / det_a
    ddpsi = (m00 * l2 - m20 * l0) / det_a

    # r1' and the reaction F = m a_G + m g e_z in the turned frame, then turned by phi; under Coulomb
    # the horizontal reaction is the law's, and the slip's rate is (sigma1, sigma2) turned by phi.
    v0, v1, v2 = -r * (ct * dphi + dpsi) + sl1, -r * st * dth + sl2, r * ct * dth
    if coulomb:
        f0, f1 = c1 * fz, c2 * fz
        sigma1 = f0 / m - ax0 - cx0 * ddphi - cx2 * ddpsi
        sigma2 = f1 / m - ay0 - cy1 * ddth - cy3 * ddw
    else:
        f0 = m * (ax0 - ddphi * dzg - r * ddpsi)
        f1 = m * (ay0 + ddth * dyg - 0.5 * st * ddw)
        sigma1 = sigma2 = 0.0
    velocity = (cphi * v0 - sphi * v1, sphi * v0 + cphi * v1, v2)
    force = (cphi * f0 - sphi * f1, sphi * f0 + cphi * f1, fz)
    slip_rate = (cphi * sigma1 - sphi * sigma2, sphi * sigma1 + cphi * sigma2)
    return (ddphi, ddth, ddpsi, ddw), velocity, force, power, hold, slip_rate


@kernel
def dissipative_moment(om1, om2, om3, st, p, stick):
    """Coefficients of the dissipative moment ``-(s1 a1 + s2 a2 + s3 e_z)`` on the rates
    omega.a1, omega.a2, omega.a3 (rad/s) at sin(theta) ``st``, N m, and rolling resistance's lever
    arm over |omega_t|, m s (its moment, ``-lever Fz (om1 a1 + om2 a2)``, waits for Fz).

    Eq. (11)'s d_i terms under the scene's sign law (exact: the segment's signs, and none from d1
    while theta' ``stick``-s: the moment that holds it is solved for) and the air layer's viscous
    moment on omega_t = (om1, om2) (:mod:`.resistance`).
    """
    if p[SIGN_LAW] == EXACT:
        s1 = 0.0 if stick else p[D1] * p[SLIP1]
        s2 = p[D2] * p[SLIP2]
        s3 = p[D3] * p[SLIP3]
    else:
        width = p[SIGN_WIDTH]
        s1 = p[D1] * smooth_sign(om1, width) if p[D1] != 0.0 else 0.0
        s2 = p[D2] * smooth_sign(om2, width) if p[D2] != 0.0 else 0.0
        s3 = p[D3] * smooth_sign(om3, width) if p[D3] != 0.0 else 0.0
    air = air_layer_damping(p[AIR], p[RADIUS], st)
    lever = p[ROLLING] * smooth_direction(om1, om2, p[SIGN_WIDTH]) if p[ROLLING] != 0.0 else 0.0
    return s1 + air * om1, s2 + air * om2, s3, lever


@kernel
def centre_arm_rate(r, st, ct, w1):
    """(dyg, dzg), m: the theta-derivative of the mass centre seen from P in the frame turned
    back by phi, where the centre sits at (0, R cos(theta) - w1 sin(theta) / 2,
    R sin(theta) + w1 cos(theta) / 2); it is the partial velocity of theta'."""
    return -(r * st + 0.5 * ct * w1), r * ct - 0.5 * st * w1


@kernel
def vertical_reaction(m, g, st, ct, dyg, dzg, dth, dw, ddth, ddw):
    """Fz = m (a_G . e_z + g), N, from theta' (rad/s), w1' (m/s), their rates and
    :func:`centre_arm_rate`: the vertical component of the reaction force on the disk at P."""
    return m * (g + ddth * dzg + dth * dth * dyg + 0.5 * ct * ddw - st * dth * dw)


@kernel
def normal_force(y, dydt, p):
    """The normal reaction Fz (N) at integrator state ``y`` from its rates ``dydt`` (:func:`rhs`).

    theta' is dtheta/dt and theta'' is u' / (du/dtheta'), so no equation of motion is solved:
    the same Fz as :func:`dynamics_at`'s, to rounding, at a fraction of its cost. (:func:`events`
    still solves the dynamics for the d1 holding ratio under the exact law while theta' sticks.)
    """
    dth = dydt[THETA]
    ddth = dydt[THETADOT] / knee_stretch(y[THETADOT], dth, p)
    flexible = p[MODEL] == FLEXIBLE
    w1 = y[W1] if flexible else 0.0
    dw = y[W1DOT] if flexible else 0.0
    ddw = dydt[W1DOT] if flexible else 0.0
    st, ct = math.sin(y[THETA]), math.cos(y[THETA])
    dyg, dzg = centre_arm_rate(p[RADIUS], st, ct, w1)
    return vertical_reaction(p[MASS], p[GRAVITY], st, ct, dyg, dzg, dth, dw, ddth, ddw)


@kernel
def rhs(t, y, p, dydt):
    """dy/dt of the integrator state, whose THETADOT slot holds theta''s knee coordinate u
    (:mod:`.coordinates`: u' = theta'' du/dtheta'); ``t`` is unused (autonomous).
    """
    dth = knee_rate(y[THETADOT], p)
    udot, velocity, _, power, _, slip_rate = dynamics_at(y, dth, p)
    dydt[X1] = velocity[0]
    dydt[Y1] = velocity[1]
    dydt[PHI] = y[PHIDOT]
    dydt[THETA] = dth
    dydt[PSI] = y[PSIDOT]
    dydt[W1] = y[W1DOT]
    dydt[PHIDOT] = udot[0]
    dydt[THETADOT] = udot[1] * knee_stretch(y[THETADOT], dth, p)
    dydt[PSIDOT] = udot[2]
    dydt[W1DOT] = udot[3]
    dydt[DISSIPATED] = power
    if p[CONTACT] == COULOMB:
        dydt[SLIP_X] = slip_rate[0]
        dydt[SLIP_Y] = slip_rate[1]


@kernel
def events(t, y, dydt, p, g):
    """Event functions of the integrator state ``y`` with rates ``dydt`` (see :func:`rhs`); each
    ends a segment when it falls from > 0 to <= 0.

    ``g[0] = theta - theta_min`` (rad) and ``g[1] = Fz`` (N, lift-off: :func:`normal_force`)
    end the run. With the exact friction law, ``g[2..4]`` end a segment of constant friction
    signs: the slipping term i's rate times its sign (a zero crossing), or, while theta' sticks,
    ``1 - |hold|`` (the d1 term can no longer hold it); with the smooth law they stay 1.
    Under Coulomb contact with the exact stick, ``g[5..7]`` end a contact segment
    (:func:`contact_switch`).
    """
    g[0] = y[THETA] - p[THETA_MIN]
    g[1] = normal_force(y, dydt, p)
    hold = holding_ratio(y, p) if p[SIGN_LAW] == EXACT and p[STICK1] == 1.0 else 0.0
    for i in range(3):
        g[2 + i] = friction_switch(y, p, i, hold)
    for i in range(3):
        g[5 + i] = contact_switch(y, dydt[THETA], p, i)


@kernel
def friction_switch(y, p, i, hold):
    """Event value of friction term ``i`` (0: d1 about a1, 1: a2, 2: a3) under the exact law.

    The slipping term's rate times its sign (rad/s), or ``1 - |hold|`` for d1 while theta'
    sticks (``hold`` from :func:`dynamics`); 1 for a term that cannot switch (smooth law, d_i = 0).
    Under the exact law the integrator carries theta' itself (no knee coordinate), so ``y`` is
    both the integrator's and the physical state.
    """
    if p[SIGN_LAW] != EXACT or not p[D1 + i] > 0.0:
        return 1.0
    if i == 0:
        return 1.0 - abs(hold) if p[STICK1] == 1.0 else p[SLIP1] * y[THETADOT]
    if i == 1:
        return -p[SLIP1 + 1] * y[PSIDOT] * math.sin(y[THETA])
    return p[SLIP1 + 2] * (y[PHIDOT] + y[PSIDOT] * math.cos(y[THETA]))


#: Under Coulomb contact's exact stick a sliding slip is caught in the knee below this many slip
#: widths (the regularised force is 0.76 of the cone's there), and, when it passes through without
#: sticking, is watched again once it leaves twice that.
CATCH_WIDTHS = 1.0


@kernel
def contact_switch(y, thetadot, p, i):
    """Event value of Coulomb contact's exact stick, switch ``i``, at integrator state ``y`` (theta'
    ``thetadot``, rad/s); 1 where switch ``i`` cannot happen (the rolling law, the smooth stick, or
    another segment's switch).

    0: while P sticks, ``mu Fz - |F_t|`` (N) of the rolling law's reaction: the cone is reached.
    1: while P slides, ``|s| - CATCH_WIDTHS w`` (m/s): the slip falls into the knee, where it may stick.
    2: while a sliding slip passes through the knee, ``2 CATCH_WIDTHS w - |s|``: it has left it.
    """
    if p[CONTACT] != COULOMB or p[EXACT_STICK] != 1.0:
        return 1.0
    if i == 0:
        if p[STUCK] != 1.0:
            return 1.0
        _, _, force, _, _, _ = dynamics_at(y, thetadot, p)
        return p[MU] * force[2] - math.hypot(force[0], force[1])
    if p[STUCK] == 1.0 or (p[PASSING] == 1.0) != (i == 2):
        return 1.0
    catch = CATCH_WIDTHS * p[SLIP_WIDTH]
    speed = math.hypot(y[SLIP_X], y[SLIP_Y])
    return speed - catch if i == 1 else 2.0 * catch - speed


#: State components the rates depend on: x1, y1 (translation), psi (the disk is round) and
#: the dissipated work enter none, so the Rosenbrock Jacobian skips their columns; under Coulomb
#: contact the slip's enter too.
JACOBIAN_COLUMNS = np.array([PHI, THETA, W1, PHIDOT, THETADOT, PSIDOT, W1DOT], dtype=np.int64)
SLIDING_JACOBIAN_COLUMNS = np.array([*JACOBIAN_COLUMNS, SLIP_X, SLIP_Y], dtype=np.int64)

#: A Jacobian column is differenced with an increment that moves each friction rate
#: (omega.a1, omega.a2, omega.a3 of Eq. 11) by at most this fraction of the smooth law's width...
KNEE_DIFFERENCE = 1e-3
#: ...where that rate is within this many widths of its knee (farther out the tanh is flat to
#: e^-2000 and the usual increment, some widths at most, cannot reach the knee).
KNEE_REACH = 1e3


@kernel
def difference_limit(j, y, p):
    """Largest finite-difference increment of state ``j`` that resolves the friction knees.

    With the smooth law the d_i moment bends over a width of its rate omega_i (rad/s); an
    increment that moves omega_i across the knee gives a secant, not the tangent, and the
    Rosenbrock steps that rely on the Jacobian collapse (a pivoting coin whose omega.a3
    sticks took 400k steps of 2e-7 s). The rates are omega_1 = theta',
    omega_2 = -psi' sin(theta), omega_3 = phi' + psi' cos(theta); for each term with
    d_i > 0 whose rate is within ``KNEE_REACH`` widths of zero, the increment of theta', phi',
    psi' or theta is held to move omega_i by at most ``KNEE_DIFFERENCE`` x width. Returns inf
    where no knee is in reach (the exact law, d_i = 0, rates far from zero, other states).
    omega_1's knee needs no limit where the integrator carries theta' as its knee
    coordinate (``p[KNEE] > 0``): there it spans c, not w (:mod:`.coordinates`).

    The slip's components (Coulomb contact): within ``KNEE_REACH`` slip widths of zero,
    ``KNEE_DIFFERENCE`` x the slip width.
    """
    if j == SLIP_X or j == SLIP_Y:
        width = p[SLIP_WIDTH]
        near = math.hypot(y[SLIP_X], y[SLIP_Y]) < KNEE_REACH * width
        return KNEE_DIFFERENCE * width if near else np.inf
    if p[SIGN_LAW] == EXACT or not (j == THETADOT or j == PHIDOT or j == PSIDOT or j == THETA):
        return np.inf  # no knee, or a state no friction rate depends on
    width = p[SIGN_WIDTH]
    reach = KNEE_REACH * width
    st, ct = math.sin(y[THETA]), math.cos(y[THETA])
    near1 = p[D1] > 0.0 and p[KNEE] == 0.0 and abs(y[THETADOT]) < reach
    near2 = p[D2] > 0.0 and abs(y[PSIDOT] * st) < reach
    near3 = p[D3] > 0.0 and abs(y[PHIDOT] + y[PSIDOT] * ct) < reach
    if j == THETADOT:  # d omega_i / d y_j of the rates in reach
        slope = 1.0 if near1 else 0.0
    elif j == PHIDOT:
        slope = 1.0 if near3 else 0.0
    elif j == PSIDOT:
        slope = max(abs(st) if near2 else 0.0, abs(ct) if near3 else 0.0)
    else:  # theta
        slope = abs(y[PSIDOT]) * max(abs(ct) if near2 else 0.0, abs(st) if near3 else 0.0)
    return KNEE_DIFFERENCE * width / slope if slope > 0.0 else np.inf


#: Names of the event functions; the first two end the run, the others a friction or contact segment.
EVENT_NAMES = ("theta_min", "liftoff", "switch_theta", "switch_a2", "switch_a3", "contact_cone", "contact_knee",
               "contact_rearm")
STOP_EVENTS = 2


@kernel
def mechanical_energy(y, p):
    """E = T + V_g + V_e at state ``y``, J."""
    m, radius, g = p[MASS], p[RADIUS], p[GRAVITY]
    w1, dw = y[W1], y[W1DOT]
    a1, _, n, rho = frame(y[PHI], y[THETA], radius)
    om = angular_velocity(a1, n, y[PHIDOT], y[THETADOT], y[PSIDOT])
    h_dot = add(scale(w1, cross(om, n)), scale(dw, n))
    v_g = add(cross(rho, om), scale(0.5, h_dot))
    if p[CONTACT] == COULOMB:
        v_g = add(v_g, (y[SLIP_X], y[SLIP_Y], 0.0))
    i1 = 0.25 * m * radius * radius
    kinetic = 0.5 * m * dot(v_g, v_g) + m / 24.0 * dot(h_dot, h_dot) + 0.5 * i1 * (dot(om, om) + dot(om, n) ** 2)
    z1 = radius * math.sin(y[THETA])
    return kinetic + m * g * (z1 + 0.5 * w1 * n[2]) + 0.5 * p[STIFFNESS] * w1 * w1


@kernel
def quasistatic_bending(y, p, force):
    """w1 at its static equilibrium under the contact force, m (the quasistatic model).

    Row w1 of the equations with w1'' = w1' = 0: the mode carries half the normal component
    of the reaction force against its stiffness, softened by the spin,
    ``w1 = -(n . F / 2) / (K_w - m |omega x n|^2 / 12)``.
    """
    a1, _, n, _ = frame(y[PHI], y[THETA], p[RADIUS])
    om_x_n = cross(angular_velocity(a1, n, y[PHIDOT], y[THETADOT], y[PSIDOT]), n)
    return -0.5 * dot(n, force) / (p[STIFFNESS] - p[MASS] / 12.0 * dot(om_x_n, om_x_n))


@kernel
def observe(Y, p):
    """Reaction force, energy and centre velocity along sampled states.

    Parameters
    ----------
    Y : ndarray, shape (n_samples, 11 or 13)
        Sampled states.
    p : ndarray
        Parameter vector.

    Returns
    -------
    out : ndarray, shape (n_samples, 8)
        Columns Fx, Fy, Fz (N), energy (J), x1', y1', z1' (m/s), w1 (m: the state's, or for the
        quasistatic model its static equilibrium, or 0 for the rigid one).
    """
    out = np.empty((Y.shape[0], 8))
    model = p[MODEL]
    for i in range(Y.shape[0]):
        _, velocity, force, _ = motion(Y[i], p)
        out[i, 0], out[i, 1], out[i, 2] = force
        out[i, 3] = mechanical_energy(Y[i], p)
        out[i, 4], out[i, 5], out[i, 6] = velocity
        if model == FLEXIBLE:
            out[i, 7] = Y[i, W1]
        elif model == QUASISTATIC:
            out[i, 7] = quasistatic_bending(Y[i], p, force)
        else:
            out[i, 7] = 0.0
    return out
