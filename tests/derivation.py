"""Independent symbolic derivation of the deformable Euler disk (Villanueva & Epstein 2005).

Built with sympy straight from the paper's energies, for checking the compiled kernel
in :mod:`pipeline.physics.dynamics`. Nothing here is taken from the kernel.

Coordinates q = (x1, y1, z1, phi, theta, psi, w1), A = Rz(phi) Rx(theta) Rz(psi) (Eq. 4).

* Kinetic energy: Eq. (5) as printed, in the entries a_ij of A and their rates.
* Gravity: V_g = m g (z1 + w1 a33 / 2) (Eq. 6 with g restored).
* Bending: V_e = K_w w1^2 / 2 (Eq. 7).
* Contact: the material rim point P (X_P, Y_P) = (-R sin psi, -R cos psi) does not move,
  v_P = r1' + A' (X_P, Y_P, 0) = J(q) q' = 0 (X_P, Y_P frozen inside A').
  The multipliers F of J^T F are the reaction on the disk at P, in N.
* Dissipation: M_f = -sum d_i tanh(omega.a_i / width) a_i (Eq. 11, sgn regularised),
  Q_phi = M_f.e_z, Q_theta = M_f.a1, Q_psi = M_f.n, Q_w1 = -beta w1'.
* Real disks' laws, on the horizontal part omega_h = omega - (omega.e_z) e_z: the air layer's
  moment -(pi/4) mu_air R^3 / sin^3(theta) omega_h, and rolling resistance's
  -delta F_z tanh(|omega_h| / width) omega_h / |omega_h| (none while F_z < 0), which holds the
  multiplier F_z and so joins the saddle-point system as a column (its generalized force per
  newton, ``Qroll``).

Lagrange's equations with multipliers, M q'' + c + dV/dq = Q + J^T F, together with the
differentiated constraint J q'' + J' q' = 0, give the saddle-point system solved in
:func:`accelerations`.
"""
import functools

import numpy as np
import sympy as sp

PARAM_NAMES = ("m", "R", "g", "Kw", "beta", "d1", "d2", "d3", "width", "delta", "mu_air", "mu", "slip_width")


def _rot_z(a):
    return sp.Matrix([[sp.cos(a), -sp.sin(a), 0], [sp.sin(a), sp.cos(a), 0], [0, 0, 1]])


def _rot_x(a):
    return sp.Matrix([[1, 0, 0], [0, sp.cos(a), -sp.sin(a)], [0, sp.sin(a), sp.cos(a)]])


def derive():
    """Return a dict of sympy expressions and the symbols they depend on."""
    x1, y1, z1, phi, theta, psi, w1 = q = sp.symbols("x1 y1 z1 phi theta psi w1", real=True)
    qd = sp.symbols("x1d y1d z1d phid thetad psid w1d", real=True)
    m, R, g, Kw, beta, d1, d2, d3, width, delta, mu_air, mu, slip_width = prm = sp.symbols(" ".join(PARAM_NAMES),
                                                                                         positive=True)
    q = sp.Matrix(q)
    qd = sp.Matrix(qd)

    A = _rot_z(phi) * _rot_x(theta) * _rot_z(psi)
    # A' = sum_j dA/dq_j q_j'  (only the angles enter A)
    Ad = sp.zeros(3, 3)
    for j in range(7):
        Ad += A.diff(q[j]) * qd[j]
    a = lambda i, j: A[i - 1, j - 1]          # noqa: E731  (1-based, as in the paper)
    ad = lambda i, j: Ad[i - 1, j - 1]        # noqa: E731
    w1d = qd[6]
    r1d = [qd[0], qd[1], qd[2]]

    # --- Eq. (5), term by term as printed ---------------------------------------------
    rigid = ad(1, 1) ** 2 + ad(1, 2) ** 2 + ad(2, 1) ** 2 + ad(2, 2) ** 2 + ad(3, 1) ** 2 + ad(3, 2) ** 2
    bend = 0
    for i in (1, 2, 3):
        s = w1 * ad(i, 3) + w1d * a(i, 3)
        bend += 4 * (s ** 2 + 3 * r1d[i - 1] * s)
    T = m / 24 * (3 * R ** 2 * rigid + 12 * (r1d[0] ** 2 + r1d[1] ** 2 + r1d[2] ** 2) + bend)
    T = sp.expand(T)

    # --- potentials ----------------------------------------------------------------
    Vg = m * g * (z1 + w1 * a(3, 3) / 2)
    Ve = Kw * w1 ** 2 / 2
    V = Vg + Ve

    # --- Lagrange: M q'' + c + dV/dq ------------------------------------------------
    # T is exactly quadratic in q', so M is its Hessian in q'.
    pmom = sp.Matrix([T.diff(v) for v in qd])                      # dT/dq'
    M = pmom.jacobian(qd)
    c = pmom.jacobian(q) * qd - sp.Matrix([T.diff(v) for v in q])  # (dM/dt) q' - dT/dq
    dV = sp.Matrix([V.diff(v) for v in q])

    # --- contact: material point P does not move -------------------------------------
    XP, YP = sp.symbols("X_P Y_P", real=True)
    vP = sp.Matrix(r1d) + Ad * sp.Matrix([XP, YP, 0])
    J = vP.jacobian(qd)                                # X_P, Y_P frozen in A'
    J = J.subs({XP: -R * sp.sin(psi), YP: -R * sp.cos(psi)})   # J(q)
    Jq = J * qd
    Jdqd = Jq.jacobian(q) * qd                         # (dJ/dt) q', full time derivative of J(q)

    # --- dissipation ----------------------------------------------------------------
    e_z = sp.Matrix([0, 0, 1])
    a1 = sp.Matrix([sp.cos(phi), sp.sin(phi), 0])
    a2 = sp.Matrix([-sp.sin(phi), sp.cos(phi), 0])
    a3 = e_z
    n = A * sp.Matrix([0, 0, 1])
    omega = qd[3] * e_z + qd[4] * a1 + qd[5] * n
    Mf = sp.zeros(3, 1)
    for di, ai in ((d1, a1), (d2, a2), (d3, a3)):
        Mf += -di * sp.tanh(omega.dot(ai) / width) * ai
    omega_h = omega - omega.dot(e_z) * e_z
    Mf += -sp.pi / 4 * mu_air * R ** 3 / sp.sin(theta) ** 3 * omega_h
    rate_h = sp.sqrt(omega_h.dot(omega_h))
    roll = -delta * sp.tanh(rate_h / width) / rate_h * omega_h   # the moment per newton of F_z
    Q = sp.Matrix([0, 0, 0, Mf.dot(e_z), Mf.dot(a1), Mf.dot(n), -beta * w1d])
    Qroll = sp.Matrix([0, 0, 0, roll.dot(e_z), roll.dot(a1), roll.dot(n), 0])

    # --- Coulomb contact: P may slide on the floor (only its third row of J q' = 0 holds) -----
    # and the floor pushes on it -mu F_z tanh(|v_P| / slip_width) v_P / |v_P|: per newton of
    # F_z, the generalized force J[:2]^T of that horizontal force.
    slip = Jq[:2, :]
    slip_speed = sp.sqrt(slip.dot(slip))
    Qslide = J[:2, :].T * (-mu * sp.tanh(slip_speed / slip_width) / slip_speed * slip)

    E = T + V
    return dict(q=q, qd=qd, prm=prm, A=A, T=T, Vg=Vg, Ve=Ve, E=E, M=M, c=c, dV=dV,
                J=J, Jdqd=Jdqd, Q=Q, Qroll=Qroll, Qslide=Qslide, omega=omega, Mf=Mf)


@functools.lru_cache(maxsize=None)
def compiled():
    """Lambdified (numpy) functions f(q, qd, prm) for M, c, dV, J, Jdqd, Q, E, T."""
    d = derive()
    args = (list(d["q"]), list(d["qd"]), list(d["prm"]))
    out = {}
    for key in ("M", "c", "dV", "J", "Jdqd", "Q", "Qroll", "Qslide", "E", "T", "Vg", "Ve"):
        out[key] = sp.lambdify(args, d[key], modules="numpy", cse=True)
    return out


def evaluate(key, q, qd, prm):
    return np.array(compiled()[key](list(q), list(qd), list(prm)), dtype=float)


def rolling_velocity(q, u, prm):
    """(x1', y1', z1') from J q' = 0, given the angular/bending rates u (4 entries).

    J's translational block is the identity, so r1' = -J[:, 3:] u.
    """
    qd = np.concatenate([np.zeros(3), np.asarray(u, dtype=float)])
    J = evaluate("J", q, qd, prm)
    assert np.allclose(J[:, :3], np.eye(3), rtol=0, atol=1e-14)
    return -J[:, 3:] @ np.asarray(u, dtype=float)


def _terms(q, qd, prm, *keys):
    """The derivation's terms ``keys`` at (q, q'): the matrices M and J as they are, the vectors flat."""
    return [evaluate(k, q, qd, prm) if k in ("M", "J") else evaluate(k, q, qd, prm).ravel() for k in keys]


def accelerations(q, qd, prm):
    """Solve [[M, -J^T - Qroll e_z^T], [J, 0]] [q''; F] = [Q - c - dV/dq; -J' q'].

    Returns (qdd (7), F (3), Q (7): the generalized dissipative force, rolling resistance's
    Qroll F_z included).
    """
    M, c, dV, J, Jdqd, Q, Qroll = _terms(q, qd, prm, "M", "c", "dV", "J", "Jdqd", "Q", "Qroll")
    K = np.zeros((10, 10))
    K[:7, :7] = M
    K[:7, 7:] = -J.T
    K[:7, 9] -= Qroll
    K[7:, :7] = J
    rhs = np.concatenate([Q - c - dV, -Jdqd])
    sol = np.linalg.solve(K, rhs)
    if sol[9] < 0.0:  # the floor pulls: no load, no rolling resistance
        K[:7, 9] += Qroll
        Qroll = 0.0 * Qroll
        sol = np.linalg.solve(K, rhs)
    return sol[:7], sol[7:], Q + Qroll * sol[9]


def sliding_accelerations(q, qd, prm):
    """Coulomb contact: solve [[M, -J3^T - Qroll - Qslide], [J3, 0]] [q''; F_z] = [Q - c - dV/dq; -J3' q'],
    where J3 is the vertical row of J (P stays on the floor) and q' may carry any slip J[:2] q'.

    Returns (qdd (7), F (3): the horizontal friction and F_z, power: the work rate of every
    dissipative force, sliding included, W).
    """
    M, c, dV, J, Jdqd, Q, Qroll, Qslide = _terms(q, qd, prm, "M", "c", "dV", "J", "Jdqd", "Q", "Qroll", "Qslide")
    K = np.zeros((8, 8))
    K[:7, :7] = M
    K[:7, 7] = -J[2] - Qroll - Qslide
    K[7, :7] = J[2]
    sol = np.linalg.solve(K, np.concatenate([Q - c - dV, [-Jdqd[2]]]))
    fz = sol[7]
    if fz < 0.0:  # the floor pulls: no load, no friction
        fz, Qroll, Qslide = 0.0, 0.0 * Qroll, 0.0 * Qslide
        K[:7, 7] = -J[2]
        sol = np.linalg.solve(K, np.concatenate([Q - c - dV, [-Jdqd[2]]]))
    slip = J[:2] @ qd
    speed = np.hypot(*slip)
    friction = -prm[11] * np.tanh(speed / prm[12]) / speed * slip * max(fz, 0.0)
    power = -(Q + Qroll * fz) @ qd - friction @ slip
    return sol[:7], np.array([*friction, sol[7]]), power
