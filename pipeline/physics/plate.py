"""Equations of motion of the rolling disk with a list of plate modes (``model: plate``).

A material point (X, Y) of the plate sits at ``r1 + A (X, Y, w)``, ``w = sum_k q_k f_k``
(Kirchhoff: no in-plane displacement, no rotary inertia of the sections); the members
(:mod:`.modes`) bring their first moments ``a_k``, modal masses ``c_k`` (orthogonal) and
stiffnesses ``K_k``. With ``s = sum a_k q_k`` (the deflected mass' moment along n),
``Q = sum c_k q_k^2`` and ``G = sum c_k q_k q_k'``, and since every shape offered has
``int X f = int Y f = 0``, the balances of the whole plate and of each mode read (all
vectors in space, ``omega = phi' e_z + theta' a1 + psi' n``, ``x = omega'``):

- momentum: ``m r1'' + (s n)'' = F - m g e_z``;
- moment about r1: ``s n x r1'' + I x + omega x I omega + 2 G (omega - (omega.n) n)
  + s g n x e_z = rho* x F + M``, with ``I = (J + Q) 1 + (J - Q) n n^T``, ``J = m R^2 / 4``,
  M the dissipative moment (Eq. 11, the air layer, rolling resistance);
- mode k: ``c_k q_k'' + a_k n.(r1'' + g e_z) + (K_k - c_k |omega x n|^2) q_k + beta q_k' = f_k(gamma*) n.F``.

Contact: the lowest point of the deformed rim, the material angle gamma* minimising the
height ``h(gamma) = e_z . A (R cos gamma, R sin gamma, w_rim(gamma))`` (Newton from the rigid
disk's gamma_p = -pi/2 - psi; :func:`contact_angle`), rests on the floor (z1 = -h(gamma*)) and
does not move: ``r1' = -omega x rho* - n w*'``, ``rho*`` its arm from r1 and
``w*' = sum q_k' f_k(gamma*)``. As gamma* moves along the rim (at ``gamma*'``, from
``dh/dgamma = 0``), the contact's material point changes: ``r1'' = -x x rho* - omega x
(omega x rho*) - 2 w*' omega x n - gamma*' omega x tau - n (w*'' + gamma*' w_gamma')``, with
``tau = d rho / d gamma`` and ``w_gamma' = sum q_k' f_k'(gamma*)``.

The modal rows are solved for q_k'' in terms of the two scalars ``n.F`` and ``n.(r1'' + g e_z)``,
those from a 2 x 2 system, and what is left is three equations affine in the three
angular accelerations (or, while theta' sticks under the exact law, in phi'', psi'' and
the moment d1 must supply): formed at four points and solved by Cramer's rule, with no
array allocated (the loop is compiled without numba's runtime). With the paper's shape
(``f = 1 - r^2 / R^2``, rim 0) this is the flexible model's motion (:mod:`.dynamics`).

What it neglects besides Kirchhoff's kinematics: the plate's thickness at the rim (the rim
is the mid-surface's edge, as in the paper); the rim's slope is kept in the contact's location,
exactly (the height is minimised, not linearised), but the model stops (``rim_contact``)
where the deflection's curvature along the rim competes with the tilt's, ``h''(gamma*) <
RIM_CURVATURE x R sin(theta)``: there the lowest point can jump along the rim.

Friction (Eq. 11) under either sign law: the exact law's segments, stick included, as for the
flexible model (:mod:`.switching`, which reads the plate's holding ratio, :func:`plate_holding_ratio`).
"""
import math

import numpy as np

from .._numba_cache import kernel
from .dynamics import dissipative_moment, friction_switch
from .coordinates import knee_rate, knee_stretch
from .kinematics import add, cross, dot, scale
from .parameters import (
    D1, DISSIPATED, FIRST_MOMENT, GRAVITY, MASS, MEMBER_FIELDS, MEMBERS, MODAL_DAMPING, MODAL_MASS,
    MODAL_STIFFNESS, N_PARAMS, N_STATE, NODAL_DIAMETERS, PHI, PHIDOT, PSI, PSIDOT, RADIUS, RIM, SIGN_LAW,
    STICK1, THETA, THETA_MIN, THETADOT, TRIG, W1, W1DOT, X1, Y1,
)
from .friction import EXACT

#: Newton iterations at most for the lowest rim point (3 reach round-off on the paper's disk).
CONTACT_ITERATIONS = 12
#: The rim's deflection curvature that ends the run: h''(gamma*) below this fraction of the
#: rigid rim's R sin(theta) (``rim_contact``).
RIM_CURVATURE = 0.5


@kernel
def member_slots(k):
    """State slots of member ``k``'s coordinate and rate: W1, W1DOT for the first, after the rolling state for the others."""
    if k == 0:
        return W1, W1DOT
    return N_STATE + 2 * k - 2, N_STATE + 2 * k - 1


@kernel
def rim_shape(p, k, cos1, sin1):
    """Member ``k``'s f, df/dgamma and d2f/dgamma2 on the rim at the material angle gamma whose
    cosine and sine are ``cos1``, ``sin1`` (cos(n gamma), sin(n gamma) by the angle-addition
    recurrence: no trigonometric call per member)."""
    base = N_PARAMS + MEMBER_FIELDS * k
    n, rim = p[base + NODAL_DIAMETERS], p[base + RIM]
    c, s = 1.0, 0.0
    for _ in range(int(n)):
        c, s = c * cos1 - s * sin1, s * cos1 + c * sin1
    if p[base + TRIG] == 1.0:
        c, s = s, -c
    return rim * c, -n * rim * s, -n * n * rim * c


@kernel
def rim_deflection(y, p, cos1, sin1):
    """The rim's deflection w_rim, its slope and curvature along gamma (m) at the material angle
    whose cosine and sine are ``cos1``, ``sin1``."""
    w = slope = curvature = 0.0
    for k in range(int(p[MEMBERS])):
        f, fg, fgg = rim_shape(p, k, cos1, sin1)
        q = y[member_slots(k)[0]]
        w += q * f
        slope += q * fg
        curvature += q * fgg
    return w, slope, curvature


@kernel
def contact_angle(y, p):
    """The lowest point of the deformed rim, by Newton's method on the height h(delta) along the rim,
    delta = gamma* - gamma_p the offset from the rigid disk's lowest point.

    Newton runs on ``tan(delta / 2)``, in which sin and cos of delta, and so of gamma*, are
    rational: no trigonometric call but psi's. Returns sin(delta), cos(delta), cos(gamma*),
    sin(gamma*), the rim's deflection, slope and curvature there (m) and h''(gamma*) (m).
    """
    r, st, ct = p[RADIUS], math.sin(y[THETA]), math.cos(y[THETA])
    c0, s0 = -math.sin(y[PSI]), -math.cos(y[PSI])        # cos, sin of gamma_p = -pi/2 - psi
    half = 0.0
    for _ in range(CONTACT_ITERATIONS):
        u = 1.0 / (1.0 + half * half)
        sd, cd = 2.0 * half * u, (1.0 - half * half) * u
        _, slope, curvature = rim_deflection(y, p, c0 * cd - s0 * sd, s0 * cd + c0 * sd)
        first, second = r * st * sd + ct * slope, r * st * cd + ct * curvature   # dh/ddelta, d2h/ddelta2
        rate = 2.0 * u                                                            # ddelta / d half
        step = first * rate / (second * rate * rate - 4.0 * first * half * u * u)
        half -= step
        if abs(step) <= 1e-8:  # converging quadratically: the step after would be ~1e-16
            break
    u = 1.0 / (1.0 + half * half)
    sd, cd = 2.0 * half * u, (1.0 - half * half) * u
    cos1, sin1 = c0 * cd - s0 * sd, s0 * cd + c0 * sd
    w, slope, curvature = rim_deflection(y, p, cos1, sin1)
    return sd, cd, cos1, sin1, w, slope, curvature, r * st * cd + ct * curvature


@kernel
def contact_arm(r, st, ct, sd, cd, w):
    """rho*, m: from r1 to the contact (rim offset delta from gamma_p, sin/cos ``sd``, ``cd``; rim
    deflection ``w``), in the frame turned back by phi."""
    return (r * sd, -r * cd * ct - w * st, -r * cd * st + w * ct)


@kernel
def plate_inertia(j, q2, v, n):
    """``I v`` with the bent plate's inertia about r1, ``I = (J + Q) 1 + (J - Q) n n^T`` (kg m^2)."""
    return add(scale(j + q2, v), scale((j - q2) * dot(v, n), n))


@kernel
def member_load(p, k, y, spin2):
    """``(K_k - c_k |omega x n|^2) q_k + beta_k q_k'`` of member ``k``, N: its elastic, spin and damping load."""
    base = N_PARAMS + MEMBER_FIELDS * k
    iq, idq = member_slots(k)
    return (p[base + MODAL_STIFFNESS] - p[base + MODAL_MASS] * spin2) * y[iq] + p[base + MODAL_DAMPING] * y[idq]


@kernel
def solve3(c0, c1, c2, b):
    """x with ``c0 x0 + c1 x1 + c2 x2 = b`` (columns c_i, 3-tuples), by Cramer's rule."""
    det = dot(c0, cross(c1, c2))
    return dot(b, cross(c1, c2)) / det, dot(c0, cross(b, c2)) / det, dot(c0, cross(c1, b)) / det


@kernel
def balance(z, stick, frame, contact, modal, moment):
    """Residual of the moment balance (module docstring) at unknowns ``z`` (3-tuple), affine in z.

    ``z`` is (phi'', theta'', psi'') (rad/s^2), or while theta' sticks (phi'', s1, psi''), s1 the
    moment (N m) about a1 that holds theta'' = 0. Returns the residual (N m), the reaction F (N),
    ``n.(r1'' + g e_z)`` (m/s^2) and ``n.F`` (N), in the frame turned back by phi.
    """
    m, rr, g, n, om, x0 = frame
    rho, tau, h1 = contact
    s, sdot, q2, g2, kappa, mu, nu, zeta, xi, spin2 = modal
    s1, s2, s3, lever, om1, om2 = moment
    hold = z[1] if stick else 0.0
    ddth = 0.0 if stick else z[1]
    x = add(add((ddth, 0.0, z[0]), scale(z[2], n)), x0)           # omega' = phi'' e_z + theta'' a1 + psi'' n + ...
    rhs_a = dot(n, cross(rho, x)) + dot(n, h1) + g * n[2] + zeta
    rhs_f = -xi - s * spin2
    det = (1.0 - mu) ** 2 - kappa * (nu - m)
    along = ((1.0 - mu) * rhs_a - kappa * rhs_f) / det           # n.(r1'' + g e_z)
    normal = ((1.0 - mu) * rhs_f - (nu - m) * rhs_a) / det        # n.F
    wdd = kappa * normal - mu * along - zeta                       # w*'' = sum f_k(gamma*) q_k''
    sdd = mu * normal - nu * along - xi                            # s''
    r1dd = add(add(cross(rho, x), h1), scale(-wdd, n))
    om_n = cross(om, n)
    force = add(add(scale(m, r1dd), scale(sdd, n)),
                add(scale(2.0 * sdot, om_n), scale(s, add(cross(x, n), cross(om, om_n)))))
    force = (force[0], force[1], force[2] + m * g)
    rolling = lever * force[2]
    couple = (-(s1 + hold + rolling * om1), -(s2 + rolling * om2), -s3)
    j = 0.25 * m * rr
    residual = add(add(scale(s, cross(n, r1dd)), plate_inertia(j, q2, x, n)), cross(om, plate_inertia(j, q2, om, n)))
    residual = add(residual, scale(2.0 * g2, add(om, scale(-dot(om, n), n))))
    residual = add(residual, scale(s * g, cross(n, (0.0, 0.0, 1.0))))
    residual = add(residual, scale(-1.0, add(cross(rho, force), couple)))
    return residual, force, along, normal


@kernel
def plate_dynamics(y, p):
    """:func:`plate_dynamics_at` at the state's own theta' (a physical state)."""
    return plate_dynamics_at(y, y[THETADOT], p)


@kernel
def plate_dynamics_at(y, thetadot, p):
    """Angular accelerations, centre velocity, reaction force, dissipated power and the contact.

    Parameters
    ----------
    y : ndarray, shape (N_STATE + 2 (members - 1),)
        State (:func:`member_slots`); its THETADOT slot is not read.
    thetadot : float
        theta', rad/s.
    p : ndarray
        Parameter vector with the members (:mod:`.parameters`).

    Returns
    -------
    udot : tuple of 3 floats
        (phi'', theta'', psi''), rad/s^2.
    velocity : tuple of 3 floats
        r1', m/s.
    force : tuple of 3 floats
        Reaction force on the disk at the contact, (Fx, Fy, Fz), N.
    power : float
        Power dissipated by the moments and the modal damping, W.
    hold : float
        Exact law, theta' sticking: the moment about a1 that holds it over d1 (else 0).
    modal : tuple of 5 floats
        cos and sin of gamma*, |omega x n|^2 (1/s^2), n.F (N) and n.(r1'' + g e_z) (m/s^2): what
        :func:`modal_acceleration` reads.
    curvature : float
        h''(gamma*), m: the height's curvature along the rim at the contact.
    """
    m, r, g = p[MASS], p[RADIUS], p[GRAVITY]
    dphi, dth, dpsi = y[PHIDOT], thetadot, y[PSIDOT]
    st, ct = math.sin(y[THETA]), math.cos(y[THETA])
    n = (0.0, -st, ct)                    # the frame turned back by phi: a1 = e_x, a2 = e_y
    om = (dth, -dpsi * st, dphi + dpsi * ct)
    om_n = cross(om, n)
    spin2 = dot(om_n, om_n)
    x0 = add((0.0, dphi * dth, 0.0), scale(dpsi, om_n))     # omega' at zero accelerations

    sd, cd, cos1, sin1, w, slope, _, curvature = contact_angle(y, p)
    rho = contact_arm(r, st, ct, sd, cd, w)
    tau = (r * cd, r * sd * ct - slope * st, r * sd * st + slope * ct)
    wdot = slope_rate = s = sdot = q2 = g2 = kappa = mu = nu = zeta = xi = damping = 0.0
    for k in range(int(p[MEMBERS])):
        base = N_PARAMS + MEMBER_FIELDS * k
        a, c, beta = p[base + FIRST_MOMENT], p[base + MODAL_MASS], p[base + MODAL_DAMPING]
        f, fg, _ = rim_shape(p, k, cos1, sin1)
        iq, idq = member_slots(k)
        q, dq = y[iq], y[idq]
        rest = member_load(p, k, y, spin2)
        wdot += f * dq
        slope_rate += fg * dq
        s += a * q
        sdot += a * dq
        q2 += c * q * q
        g2 += c * q * dq
        kappa += f * f / c
        mu += f * a / c
        nu += a * a / c
        zeta += f * rest / c
        xi += a * rest / c
        damping += beta * dq * dq
    om_tau = cross(om, tau)
    gamma_rate = -(om_tau[2] + n[2] * slope_rate) / curvature
    h1 = add(add(cross(om, cross(rho, om)), scale(-2.0 * wdot, om_n)),
             add(scale(-gamma_rate, om_tau), scale(-slope_rate * gamma_rate, n)))

    om1, om2, om3 = om
    stick = p[SIGN_LAW] == EXACT and p[STICK1] == 1.0
    s1, s2, s3, lever = dissipative_moment(om1, om2, om3, st, p, stick)
    frame = (m, r * r, g, n, om, x0)
    contact = (rho, tau, h1)
    modal = (s, sdot, q2, g2, kappa, mu, nu, zeta, xi, spin2)
    moment = (s1, s2, s3, lever, om1, om2)
    # Everything is affine in z: its values at z = 0 and the unit vectors give the solution and,
    # combined with its weights, the force and the two scalars there.
    b, f0, a0, n0 = balance((0.0, 0.0, 0.0), stick, frame, contact, modal, moment)
    r1, f1, a1, n1 = balance((1.0, 0.0, 0.0), stick, frame, contact, modal, moment)
    r2, f2, a2, n2 = balance((0.0, 1.0, 0.0), stick, frame, contact, modal, moment)
    r3, f3, a3, n3 = balance((0.0, 0.0, 1.0), stick, frame, contact, modal, moment)
    minus_b = scale(-1.0, b)
    z = solve3(add(r1, minus_b), add(r2, minus_b), add(r3, minus_b), minus_b)
    rest = 1.0 - z[0] - z[1] - z[2]
    force = add(add(scale(rest, f0), scale(z[0], f1)), add(scale(z[1], f2), scale(z[2], f3)))
    along = rest * a0 + z[0] * a1 + z[1] * a2 + z[2] * a3
    normal = rest * n0 + z[0] * n1 + z[1] * n2 + z[2] * n3

    power = s1 * om1 + s2 * om2 + s3 * om3 + lever * force[2] * (om1 * om1 + om2 * om2) + damping
    hold = z[1] / p[D1] if stick else 0.0
    udot = (z[0], 0.0 if stick else z[1], z[2])
    v = add(cross(rho, om), scale(-wdot, n))
    sphi, cphi = math.sin(y[PHI]), math.cos(y[PHI])
    velocity = (cphi * v[0] - sphi * v[1], sphi * v[0] + cphi * v[1], v[2])
    force = (cphi * force[0] - sphi * force[1], sphi * force[0] + cphi * force[1], force[2])
    return udot, velocity, force, power, hold, (cos1, sin1, spin2, normal, along), curvature


@kernel
def plate_holding_ratio(y, p):
    """Exact friction law, theta' sticking: the d1 moment needed to hold it, over d1 (0 otherwise)."""
    return plate_dynamics(y, p)[4]


@kernel
def modal_acceleration(y, p, k, modal):
    """q_k'' of member ``k`` (m/s^2 for a free mode's rim amplitude), from :func:`plate_dynamics_at`'s ``modal``."""
    cos1, sin1, spin2, normal, along = modal
    base = N_PARAMS + MEMBER_FIELDS * k
    return ((rim_shape(p, k, cos1, sin1)[0] * normal - p[base + FIRST_MOMENT] * along - member_load(p, k, y, spin2))
            / p[base + MODAL_MASS])


@kernel
def plate_rhs(t, y, p, dydt):
    """dy/dt of the plate model's integrator state (theta''s knee coordinate in THETADOT, as
    :func:`pipeline.physics.dynamics.rhs`); ``t`` is unused (autonomous)."""
    dth = knee_rate(y[THETADOT], p)
    udot, velocity, _, power, _, modal, _ = plate_dynamics_at(y, dth, p)
    dydt[X1] = velocity[0]
    dydt[Y1] = velocity[1]
    dydt[PHI] = y[PHIDOT]
    dydt[THETA] = dth
    dydt[PSI] = y[PSIDOT]
    dydt[PHIDOT] = udot[0]
    dydt[THETADOT] = udot[1] * knee_stretch(y[THETADOT], dth, p)
    dydt[PSIDOT] = udot[2]
    dydt[DISSIPATED] = power
    for k in range(int(p[MEMBERS])):
        iq, idq = member_slots(k)
        dydt[iq] = y[idq]
        dydt[idq] = modal_acceleration(y, p, k, modal)


#: The plate model's events: the first three end the run, the others a segment of the exact
#: friction law (:func:`pipeline.physics.dynamics.friction_switch`).
PLATE_EVENT_NAMES = ("theta_min", "liftoff", "rim_contact", "switch_theta", "switch_a2", "switch_a3")
PLATE_STOP_EVENTS = 3


@kernel
def plate_events(t, y, dydt, p, g):
    """``g[0] = theta - theta_min`` (rad), ``g[1] = Fz`` (N), ``g[2] = h''(gamma*) / (R sin theta)
    - RIM_CURVATURE``: the stops of the plate model (each when it falls to <= 0); ``g[3..5]`` the
    exact friction law's switches, as :func:`pipeline.physics.dynamics.events`' ``g[2..4]``."""
    _, _, force, _, hold, _, curvature = plate_dynamics_at(y, dydt[THETA], p)
    g[0] = y[THETA] - p[THETA_MIN]
    g[1] = force[2]
    g[2] = curvature / (p[RADIUS] * math.sin(y[THETA])) - RIM_CURVATURE
    for i in range(3):
        g[PLATE_STOP_EVENTS + i] = friction_switch(y, p, i, hold)


@kernel
def plate_energy(y, p):
    """E = T + V_g + V_e of the plate model at physical state ``y``, J, and z1 (m)."""
    m, r, g = p[MASS], p[RADIUS], p[GRAVITY]
    st, ct = math.sin(y[THETA]), math.cos(y[THETA])
    n = (0.0, -st, ct)
    om = (y[THETADOT], -y[PSIDOT] * st, y[PHIDOT] + y[PSIDOT] * ct)
    sd, cd, cos1, sin1, w, _, _, _ = contact_angle(y, p)
    rho = contact_arm(r, st, ct, sd, cd, w)
    wdot = s = sdot = q2 = modal_kinetic = elastic = 0.0
    for k in range(int(p[MEMBERS])):
        base = N_PARAMS + MEMBER_FIELDS * k
        a, c = p[base + FIRST_MOMENT], p[base + MODAL_MASS]
        iq, idq = member_slots(k)
        q, dq = y[iq], y[idq]
        wdot += rim_shape(p, k, cos1, sin1)[0] * dq
        s += a * q
        sdot += a * dq
        q2 += c * q * q
        modal_kinetic += 0.5 * c * dq * dq
        elastic += 0.5 * p[base + MODAL_STIFFNESS] * q * q
    v = add(cross(rho, om), scale(-wdot, n))
    inertia_om = plate_inertia(0.25 * m * r * r, q2, om, n)
    kinetic = 0.5 * m * dot(v, v) + s * dot(v, cross(om, n)) + 0.5 * dot(om, inertia_om) + sdot * dot(v, n)
    z1 = -rho[2]
    return kinetic + modal_kinetic + m * g * z1 + g * s * n[2] + elastic, z1


@kernel
def plate_observe(Y, p):
    """Reaction force, energy, centre velocity and z1 along sampled plate states: columns Fx, Fy,
    Fz (N), energy (J), x1', y1', z1' (m/s), z1 (m); (n_samples, 8)."""
    out = np.empty((Y.shape[0], 8))
    for i in range(Y.shape[0]):
        _, velocity, force, _, _, _, _ = plate_dynamics(Y[i], p)
        out[i, 0], out[i, 1], out[i, 2] = force
        out[i, 3], out[i, 7] = plate_energy(Y[i], p)
        out[i, 4], out[i, 5], out[i, 6] = velocity
    return out
