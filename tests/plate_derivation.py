"""Independent symbolic derivation of a rolling, deformable disk with N plate modes.

A generalization of :mod:`derivation` (the one-mode model of Villanueva & Epstein 2005) to N
Kirchhoff plate modes whose rims deflect, built with sympy straight from the energies, for
checking a compiled kernel. Nothing here is taken from the ``pipeline`` package.

Coordinates q = (x1, y1, z1, phi, theta, psi, q_1, ..., q_N), A = Rz(phi) Rx(theta) Rz(psi).
A material point at plate coordinates (X, Y) sits at r = r1 + A (X, Y, w), with the
deflection w = sum_k q_k f_k(X, Y) and no in-plane displacement.

* Kinetic energy: r' = r1' + A' (X, Y, w) + A (0, 0, w') is linear in the monomials
  1, X, Y, f_1, ..., f_N; T = 1/2 int sigma |r'|^2 dA is the sum over pairs of monomials of
  the dot products of their coefficient vectors times the integral of the pair's product
  (:data:`_MOMENTS`: int sigma = m, int sigma X^2 = int sigma Y^2 = m R^2 / 4,
  int sigma f_k = a_k, int sigma f_k f_l = c_k delta_kl, every other pair 0).
* Gravity: V_g = g int sigma e_z . r dA over the same moments, i.e.
  m g z1 + g (e_z . A e3) sum_k a_k q_k; bending: V_e = 1/2 sum_k K_k q_k^2.
* Rim: member k, (n_k, trig_k, W_k, a_k, c_k, K_k), has f_k(R cos g, R sin g) = W_k cos(n_k g)
  or W_k sin(n_k g), g the material angle on the rim from the body X axis.
* Contact: the lowest point of the deformed rim, the material angle gamma* at which
  h(g, q) = e_z . A (R cos g, R sin g, w_rim(g)) is least, so H = dh/dg = 0 there. It is found
  by Newton from the rigid one, gamma_0 = -pi/2 - psi (:func:`contact_angle`).
  With P(g, q) = r1 + A (R cos g, R sin g, w_rim(g)) the material rim point, J(q, g) = dP/dq
  at fixed g, and rolling is v_P = J(q, gamma*(q)) q' = 0 (its vertical row is the rate of the
  holonomic z1 + h(gamma*(q), q) = 0, since dh/dg = 0 at gamma*). The multipliers F of J^T F
  are the reaction on the disk at the contact, spatial frame, in N.
* Constraint acceleration: d/dt (J q') = J q'' + kappa with
  kappa = [d(J q')/dq] q' + [d(J q')/dg] gamma*', where gamma*' follows from differentiating
  H(gamma*(q), q) = 0 in time: gamma*' = -(dH/dq . q') / (dH/dg).
* Non-conservative forces: a constant couple M (spatial), Q_phi = M . e_z, Q_theta = M . a1,
  Q_psi = M . n with a1 = (cos phi, sin phi, 0), n = A e3; modal damping Q_{q_k} = -beta q_k'.

Lagrange's equations with multipliers, M q'' + c + dV/dq = Q + J^T F, together with
J q'' + kappa = 0, give the saddle-point system solved in :func:`accelerations`.
"""
import functools

import numpy as np
import sympy as sp

#: The scalar parameters ahead of the members' (W_k, a_k, c_k, K_k) in a parameter vector.
PARAM_NAMES = ("m", "R", "g", "beta", "Mx", "My", "Mz")

#: Newton's iterations allowed for the contact angle.
_NEWTON_STEPS = 50


def _rot_z(a):
    return sp.Matrix([[sp.cos(a), -sp.sin(a), 0], [sp.sin(a), sp.cos(a), 0], [0, 0, 1]])


def _rot_x(a):
    return sp.Matrix([[1, 0, 0], [0, sp.cos(a), -sp.sin(a)], [0, sp.sin(a), sp.cos(a)]])


def _moments(X, Y, F, m, R, a, c):
    """The disk's mass moments: a map from each product of two of 1, X, Y, f_k to its integral.

    Parameters
    ----------
    X, Y : sympy.Symbol
        The plate coordinates.
    F : list of sympy.Symbol
        Stand-ins for the mode shapes f_k(X, Y).
    m, R : sympy.Symbol
        Mass and radius.
    a, c : list of sympy.Symbol
        int sigma f_k dA and int sigma f_k^2 dA.

    Returns
    -------
    dict
        Monomial (sympy expression) -> int sigma monomial dA, for the monomials of degree 0, 1
        and 2 in (X, Y, f_1, ..., f_N).
    """
    table = {sp.Integer(1): m, X: 0, Y: 0, X ** 2: m * R ** 2 / 4, Y ** 2: m * R ** 2 / 4, X * Y: 0}
    for k, fk in enumerate(F):
        table[fk] = a[k]
        table[X * fk] = 0
        table[Y * fk] = 0
        for l, fl in enumerate(F):
            table[fk * fl] = c[k] if k == l else 0
    return table


def _linear_coefficients(v, monomials):
    """Split the vector ``v``, linear in ``monomials`` (1 first), into one coefficient vector each."""
    rest = {s: 0 for s in monomials[1:]}
    out = [v.subs(rest)]
    for s in monomials[1:]:
        cs = v.diff(s)
        assert all(e.diff(t) == 0 for e in cs for t in monomials[1:]), "not linear in the monomials"
        out.append(cs)
    return out


def signature(members):
    """The part of ``members`` that fixes the symbolic model: ((n_k, trig_k), ...).

    Parameters
    ----------
    members : sequence of tuple
        (n, trig, W, a, c, K) per mode.

    Returns
    -------
    tuple of tuple
        (n_k, trig_k) per mode, hashable (the cache key of :func:`derive`).
    """
    out = []
    for n, trig, *_ in members:
        if trig not in ("cos", "sin") or int(n) != n or n < 0:
            raise ValueError(f"a member needs an integer n >= 0 and trig 'cos' or 'sin', not {(n, trig)}")
        out.append((int(n), trig))
    return tuple(out)


@functools.lru_cache(maxsize=None)
def derive(sig):
    """The symbolic model for the members' signature ``sig``.

    Parameters
    ----------
    sig : tuple of tuple
        ((n_k, trig_k), ...), from :func:`signature`.

    Returns
    -------
    dict
        sympy objects: ``q``, ``qd`` (coordinates and rates), ``gamma`` (the rim angle symbol),
        ``prm`` (:data:`PARAM_NAMES` then W_k, a_k, c_k, K_k per member), ``A``, ``T``, ``V``,
        ``E`` = T + V, ``M`` (mass matrix), ``c`` ((dM/dt) q' - dT/dq), ``dV``, ``Q``,
        ``J`` (rim point's velocity Jacobian at ``gamma``), ``kappa`` (d/dt (J q') - J q'',
        at gamma = gamma*), ``h``, ``H`` = dh/dgamma, ``Hg`` = d2h/dgamma2.
    """
    N = len(sig)
    rigid = sp.symbols("x1 y1 z1 phi theta psi", real=True)
    modal = [sp.Symbol(f"q{k + 1}", real=True) for k in range(N)]
    q = sp.Matrix([*rigid, *modal])
    qd = sp.Matrix([sp.Symbol(f"{s}d", real=True) for s in q])
    gamma = sp.Symbol("gamma", real=True)
    m, R, g, beta = sp.symbols("m R g beta", positive=True)
    Mc = sp.Matrix(sp.symbols("Mx My Mz", real=True))
    W = [sp.Symbol(f"W{k + 1}", real=True) for k in range(N)]
    a = [sp.Symbol(f"a{k + 1}", real=True) for k in range(N)]
    c = [sp.Symbol(f"c{k + 1}", positive=True) for k in range(N)]
    K = [sp.Symbol(f"K{k + 1}", positive=True) for k in range(N)]
    prm = [m, R, g, beta, *Mc, *(s for k in range(N) for s in (W[k], a[k], c[k], K[k]))]
    z1, phi, theta, psi = rigid[2:]
    r1, r1d = sp.Matrix(q[:3]), sp.Matrix(qd[:3])
    e_z = sp.Matrix([0, 0, 1])

    A = _rot_z(phi) * _rot_x(theta) * _rot_z(psi)
    Ad = sum((A.diff(q[j]) * qd[j] for j in (3, 4, 5)), sp.zeros(3, 3))

    # --- energies over the disk, through its mass moments --------------------------------
    X, Y = sp.symbols("X Y", real=True)
    F = [sp.Symbol(f"f{k + 1}", real=True) for k in range(N)]
    monomials = [sp.Integer(1), X, Y, *F]
    moment = _moments(X, Y, F, m, R, a, c)
    w = sum((modal[k] * F[k] for k in range(N)), sp.Integer(0))
    wd = sum((qd[6 + k] * F[k] for k in range(N)), sp.Integer(0))
    r = r1 + A * sp.Matrix([X, Y, w])
    rd = r1d + Ad * sp.Matrix([X, Y, w]) + A * sp.Matrix([0, 0, wd])
    b = _linear_coefficients(rd, monomials)
    T = sum((moment[monomials[i] * monomials[j]] * b[i].dot(b[j])
             for i in range(len(monomials)) for j in range(len(monomials))), sp.Integer(0)) / 2
    rz = _linear_coefficients(sp.Matrix([r[2]]), monomials)
    Vg = g * sum((moment[s] * rz[i][0] for i, s in enumerate(monomials)), sp.Integer(0))
    V = Vg + sum((K[k] * modal[k] ** 2 for k in range(N)), sp.Integer(0)) / 2

    # --- Lagrange: M q'' + c + dV/dq ---------------------------------------------------
    pmom = sp.Matrix([T.diff(v) for v in qd])                        # dT/dq'
    M = pmom.jacobian(qd)                                            # T is quadratic in q'
    cvec = pmom.jacobian(q) * qd - sp.Matrix([T.diff(v) for v in q])
    dV = sp.Matrix([V.diff(v) for v in q])

    # --- contact: the material rim point at gamma --------------------------------------
    trig = {"cos": sp.cos, "sin": sp.sin}
    w_rim = sum((modal[k] * W[k] * trig[t](n * gamma) for k, (n, t) in enumerate(sig)), sp.Integer(0))
    P = r1 + A * sp.Matrix([R * sp.cos(gamma), R * sp.sin(gamma), w_rim])
    h = P[2] - z1
    H = h.diff(gamma)
    Hg = H.diff(gamma)
    J = P.jacobian(q)
    Jq = J * qd
    gamma_rate = -(sp.Matrix([H]).jacobian(q) * qd)[0] / Hg
    kappa = Jq.jacobian(q) * qd + Jq.diff(gamma) * gamma_rate

    # --- non-conservative forces -------------------------------------------------------
    a1 = sp.Matrix([sp.cos(phi), sp.sin(phi), 0])
    n_axis = A * e_z
    Q = sp.Matrix([0, 0, 0, Mc.dot(e_z), Mc.dot(a1), Mc.dot(n_axis), *(-beta * qd[6 + k] for k in range(N))])

    return dict(q=q, qd=qd, gamma=gamma, prm=prm, A=A, T=T, V=V, E=T + V, M=M, c=cvec, dV=dV, Q=Q,
                J=J, kappa=kappa, h=h, H=H, Hg=Hg)


@functools.lru_cache(maxsize=None)
def compiled(sig):
    """Lambdified (numpy) functions of the model for the signature ``sig`` (as :func:`derive`'s).

    Returns
    -------
    dict
        ``terms(q, qd, gamma, prm)`` -> [M, c, dV, Q, J, kappa]; ``E(q, qd, prm)`` (it accepts
        complex arguments, for complex-step derivatives); ``J(q, gamma, prm)``;
        ``rim(q, gamma, prm)`` -> (h, H, Hg).
    """
    d = derive(sig)
    q, qd, gamma, prm = list(d["q"]), list(d["qd"]), d["gamma"], d["prm"]
    keys = ("M", "c", "dV", "Q", "J", "kappa")
    return dict(
        terms=sp.lambdify((q, qd, gamma, prm), [d[k] for k in keys], modules="numpy", cse=True),
        E=sp.lambdify((q, qd, prm), d["E"], modules="numpy", cse=True),
        J=sp.lambdify((q, gamma, prm), d["J"], modules="numpy", cse=True),
        rim=sp.lambdify((q, gamma, prm), [d["h"], d["H"], d["Hg"]], modules="numpy", cse=True),
    )


def parameters(*, m, R, g, beta, M, members):
    """The parameter vector of the lambdified functions: :data:`PARAM_NAMES`, then W, a, c, K per member.

    Parameters
    ----------
    m, R, g, beta : float
        Mass (kg), radius (m), gravity (m/s^2), modal damping (kg/s).
    M : array_like, shape (3,)
        The constant couple, spatial frame (N m).
    members : sequence of tuple
        (n, trig, W, a, c, K) per mode.

    Returns
    -------
    numpy.ndarray
    """
    return np.array([m, R, g, beta, *np.asarray(M, dtype=float),
                     *(v for *_, W, a, c, K in members for v in (W, a, c, K))], dtype=float)


def contact_angle(q, prm, sig):
    """The material angle gamma* of the deformed rim's lowest point, by Newton from -pi/2 - psi.

    Parameters
    ----------
    q : array_like
        The coordinates (6 + N).
    prm : numpy.ndarray
        From :func:`parameters`.
    sig : tuple of tuple
        From :func:`signature`.

    Returns
    -------
    float
        gamma*, with dh/dgamma = 0 to full precision and d2h/dgamma2 > 0.

    Raises
    ------
    RuntimeError
        If Newton does not converge or ends at no minimum.
    """
    rim = compiled(sig)["rim"]
    q = list(q)
    gamma = -np.pi / 2 - q[5]
    for _ in range(_NEWTON_STEPS):
        _, H, Hg = rim(q, gamma, prm)
        step = H / Hg
        gamma -= step
        if abs(step) <= 4 * np.finfo(float).eps * max(1.0, abs(gamma)):
            break
    else:
        raise RuntimeError(f"Newton for the contact angle did not converge (last step {step:.3e})")
    if rim(q, gamma, prm)[2] <= 0.0:
        raise RuntimeError("the contact angle found is no lowest point of the rim")
    return gamma


def constrained_state(angles, rates, modal, modal_rates, prm, sig):
    """The coordinates and rates that satisfy the contact, with x1 = y1 = 0.

    Parameters
    ----------
    angles, rates : array_like, shape (3,)
        (phi, theta, psi) and their rates.
    modal, modal_rates : array_like, shape (N,)
        q_k and q_k'.
    prm, sig
        As for :func:`contact_angle`.

    Returns
    -------
    q, qd : numpy.ndarray
        z1 = -h(gamma*) and r1' = -J[:, 3:] u, u the given rates (J's translational block is I).
    gamma : float
        gamma*.
    """
    q = np.concatenate([np.zeros(3), np.asarray(angles, float), np.atleast_1d(np.asarray(modal, float))])
    gamma = contact_angle(q, prm, sig)
    q[2] = -compiled(sig)["rim"](list(q), gamma, prm)[0]
    u = np.concatenate([np.asarray(rates, float), np.atleast_1d(np.asarray(modal_rates, float))])
    J = np.array(compiled(sig)["J"](list(q), gamma, prm), dtype=float)
    assert np.array_equal(J[:, :3], np.eye(3))
    return q, np.concatenate([-J[:, 3:] @ u, u]), gamma


def accelerations(angles, rates, modal, modal_rates, *, m, R, g, beta, M, members):
    """Solve [[M, -J^T], [J, 0]] [q''; F] = [Q - c - dV/dq; -kappa] at a rolling state.

    Parameters
    ----------
    angles : array_like, shape (3,)
        (phi, theta, psi), rad.
    rates : array_like, shape (3,)
        (phi', theta', psi'), rad/s.
    modal, modal_rates : array_like, shape (N,)
        q_k (m per unit W_k) and q_k'.
    m, R, g, beta : float
        Mass (kg), radius (m), gravity (m/s^2), modal damping (kg/s).
    M : array_like, shape (3,)
        Constant couple on the disk, spatial frame (N m).
    members : sequence of tuple
        (n, trig, W, a, c, K) per mode: the rim shape W cos(n g) or W sin(n g), int sigma f dA,
        int sigma f^2 dA and the modal stiffness.

    Returns
    -------
    dict
        ``angular``: (phi'', theta'', psi''); ``modal``: q_k'' (N,); ``translational``: r1'' (3,);
        ``force``: (Fx, Fy, Fz), the floor's reaction on the disk (N); ``gamma``: gamma*;
        ``z1``: the centre's height; ``velocity``: r1' (3,); ``energy``: T + V (J).
        x1 and y1 do not matter (taken 0).
    """
    sig = signature(members)
    prm = parameters(m=m, R=R, g=g, beta=beta, M=M, members=members)
    q, qd, gamma = constrained_state(angles, rates, modal, modal_rates, prm, sig)
    f = compiled(sig)
    Mm, c, dV, Q, J, kappa = (np.array(t, dtype=float) for t in f["terms"](list(q), list(qd), gamma, prm))
    n = len(q)
    S = np.zeros((n + 3, n + 3))
    S[:n, :n] = Mm
    S[:n, n:] = -J.T
    S[n:, :n] = J
    sol = np.linalg.solve(S, np.concatenate([Q.ravel() - c.ravel() - dV.ravel(), -kappa.ravel()]))
    return {"angular": sol[3:6], "modal": sol[6:n], "translational": sol[:3], "force": sol[n:],
            "gamma": float(gamma), "z1": float(q[2]), "velocity": qd[:3],
            "energy": float(f["E"](list(q), list(qd), prm))}
