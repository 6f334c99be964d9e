"""The compiled equations of motion agree with an independent sympy derivation.

The derivation (tests/derivation.py) starts from the paper's energies, Eqs. (5)-(7) with g
restored in (6), the "material contact point does not move" constraint, the
dissipative moment of Eq. (11), rolling resistance and the air layer; it never looks at
pipeline.physics.dynamics.
"""
import os
import sys

import numpy as np
import pytest
import sympy as sp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import derivation as D  # noqa: E402

from pipeline.physics import dynamics, parameters as P  # noqa: E402

N_STATES = 40
G = 9.81
RTOL = 1e-10


def _random_case(rng):
    E = np.exp(rng.uniform(np.log(1e9), np.log(4e11)))
    rho = rng.uniform(1000.0, 20000.0)
    nu = rng.uniform(0.0, 0.45)
    R = np.exp(rng.uniform(np.log(0.01), np.log(1.0)))
    c = R * rng.uniform(0.005, 0.05)
    m = rho * c * np.pi * R ** 2
    Kw = 2 * np.pi * E * c ** 3 / (3 * (1 - nu) * R ** 2)
    beta = rng.uniform(0.0, 200.0)
    d1, d2, d3 = rng.uniform(0.0, 30.0, 3)
    width = np.exp(rng.uniform(np.log(1e-3), np.log(1.0)))
    delta = R * rng.uniform(0.0, 0.2)                          # rolling resistance, m
    mu_air = np.exp(rng.uniform(np.log(1e-3), np.log(1.0)))    # air layer, Pa s (above 1e-3, its moment shows)
    mu = rng.uniform(0.05, 1.0)                                # Coulomb contact
    slip_width = np.exp(rng.uniform(np.log(1e-6), np.log(1e-1)))  # m/s
    prm = np.array([m, R, G, Kw, beta, d1, d2, d3, width, delta, mu_air, mu, slip_width])

    phi = rng.uniform(-np.pi, np.pi)
    theta = np.radians(rng.uniform(5.0, 85.0))
    psi = rng.uniform(-np.pi, np.pi)
    w1 = rng.normal() * 1e-4 * R
    rates = rng.choice([-1.0, 1.0], 3) * np.exp(rng.uniform(np.log(0.3), np.log(20.0), 3))  # F_z > 0 in half
    w1d = rng.normal() * 1e-3
    u = np.array([*rates, w1d])
    x1, y1 = rng.normal(size=2)
    q = np.array([x1, y1, R * np.sin(theta), phi, theta, psi, w1])
    r1d = D.rolling_velocity(q, u, prm)
    qd = np.concatenate([r1d, u])

    p = np.zeros(P.N_PARAMS)
    p[P.MASS] = m
    p[P.RADIUS] = R
    p[P.GRAVITY] = G
    p[P.STIFFNESS] = Kw
    p[P.DAMPING] = beta
    p[P.D1], p[P.D2], p[P.D3] = d1, d2, d3
    p[P.SIGN_WIDTH] = width
    p[P.ROLLING], p[P.AIR] = delta, mu_air
    p[P.MU], p[P.MU_KINETIC], p[P.SLIP_WIDTH] = mu, mu, slip_width
    p[P.THETA_MIN] = 0.0
    y = np.zeros(P.N_STATE)
    y[P.X1], y[P.Y1] = x1, y1
    y[P.PHI], y[P.THETA], y[P.PSI], y[P.W1] = phi, theta, psi, w1
    y[P.PHIDOT], y[P.THETADOT], y[P.PSIDOT], y[P.W1DOT] = u
    return dict(q=q, qd=qd, prm=prm, p=p, y=y, u=u)


def _rel(a, b, floor=1e-300):
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), floor))


@pytest.fixture(scope="module")
def cases():
    rng = np.random.default_rng(20050621)
    out = []
    for _ in range(N_STATES):
        case = _random_case(rng)
        qdd, F, Q = D.accelerations(case["q"], case["qd"], case["prm"])
        case.update(qdd=qdd, F=F, Q=Q)
        case["kernel"] = dynamics.motion(case["y"].copy(), case["p"].copy())
        out.append(case)
    return out


# --- self-consistency of the derivation itself ------------------------------------

def test_constraint_forces_match_paper_eqs_13_to_18():
    """J^T F from 'P does not move' is the right-hand side printed in Eqs. (13)-(18)."""
    d = D.derive()
    x1, y1, z1, phi, theta, psi, w1 = d["q"]
    R = d["prm"][1]
    l1, l2, l3 = sp.symbols("lambda1:4")
    JtF = d["J"].T * sp.Matrix([l1, l2, l3])
    paper = sp.Matrix([
        l1, l2, l3,
        R * sp.cos(theta) * (l1 * sp.cos(phi) + l2 * sp.sin(phi)),
        R * (-l1 * sp.sin(phi) * sp.sin(theta) + l2 * sp.cos(phi) * sp.sin(theta)
             - l3 * sp.cos(theta)),
        R * (l1 * sp.cos(phi) + l2 * sp.sin(phi)),
        0,
    ])
    assert all(sp.simplify(e) == 0 for e in (JtF - paper))


def test_derivation_energy_balance(cases):
    """dE/dt = Q . q' along the derived accelerations (constraint forces do no work)."""
    d = D.derive()
    E = d["E"]
    qdd = sp.Matrix(sp.symbols("qdd0:7"))
    dEdt = (sp.Matrix([E.diff(v) for v in d["q"]]).T * d["qd"]
            + sp.Matrix([E.diff(v) for v in d["qd"]]).T * qdd)[0]
    f = sp.lambdify((list(d["q"]), list(d["qd"]), list(qdd), list(d["prm"])), dEdt,
                    modules="numpy", cse=True)
    worst = 0.0
    for cs in cases:
        lhs = f(list(cs["q"]), list(cs["qd"]), list(cs["qdd"]), list(cs["prm"]))
        rhs = float(cs["Q"] @ cs["qd"])
        # scale: the largest single power flow, |dE/dq . q'|
        scale = abs(float(np.abs(D.evaluate("dV", cs["q"], cs["qd"], cs["prm"]).ravel()
                                 * cs["qd"]).sum())) + abs(rhs) + 1e-300
        err = abs(lhs - rhs) / scale
        worst = max(worst, err)
    assert worst < 1e-9, worst


def test_rigid_kinetic_energy_matches_physics_md_form(cases):
    """Eq. (5) equals m/2|r1'|^2 + mR^2/8(|A'e1|^2+|A'e2|^2) + m/6|(n w1)'|^2 + m/2 r1'.(n w1)'."""
    d = D.derive()
    A = d["A"]
    q, qd = d["q"], d["qd"]
    m, R = d["prm"][0], d["prm"][1]
    Ad = sum((A.diff(q[j]) * qd[j] for j in range(7)), sp.zeros(3, 3))
    r1d = sp.Matrix(qd[:3])
    nw = A[:, 2] * q[6]
    nwd = nw.jacobian(q) * qd
    T2 = (m / 2 * r1d.dot(r1d) + m * R ** 2 / 8 * (Ad[:, 0].dot(Ad[:, 0]) + Ad[:, 1].dot(Ad[:, 1]))
          + m / 6 * nwd.dot(nwd) + m / 2 * r1d.dot(nwd))
    f = sp.lambdify((list(q), list(qd), list(d["prm"])), T2, modules="numpy")
    for cs in cases:
        T = float(D.evaluate("T", cs["q"], cs["qd"], cs["prm"]))
        assert abs(f(list(cs["q"]), list(cs["qd"]), list(cs["prm"])) - T) <= 1e-13 * abs(T)


# --- kernel against derivation ----------------------------------------------------

def test_velocity_matches_rolling(cases):
    worst = 0.0
    for cs in cases:
        _, velocity, _, _ = cs["kernel"]
        err = _rel(velocity, cs["qd"][:3])
        worst = max(worst, err)
        assert err < RTOL, (err, cs["y"], cs["p"])
    print(f"velocity: worst relative error {worst:.2e}")


def test_accelerations_match(cases):
    worst = 0.0
    for cs in cases:
        udot, _, _, _ = cs["kernel"]
        err = _rel(udot, cs["qdd"][3:])
        worst = max(worst, err)
        assert err < RTOL, (err, udot, cs["qdd"][3:], cs["y"], cs["p"])
        # w1'' can dominate the norm: check the angular block on its own, and each
        # component against itself (floor 1e-12 of the vector norm)
        udot = np.asarray(udot)
        ang = cs["qdd"][3:6]
        assert np.linalg.norm(udot[:3] - ang) <= RTOL * np.linalg.norm(ang) + 1e-300
        floor = 1e-12 * np.linalg.norm(cs["qdd"][3:])
        assert np.all(np.abs(udot - cs["qdd"][3:]) <= 1e-9 * np.abs(cs["qdd"][3:]) + floor)
    print(f"udot: worst relative error {worst:.2e}")


def test_contact_force_matches(cases):
    worst = 0.0
    for cs in cases:
        _, _, force, _ = cs["kernel"]
        err = _rel(force, cs["F"])
        worst = max(worst, err)
        assert err < RTOL, (err, force, cs["F"], cs["y"], cs["p"])
    print(f"force: worst relative error {worst:.2e}")


def test_dissipated_power_matches(cases):
    worst = 0.0
    for cs in cases:
        _, _, _, power = cs["kernel"]
        ref = -float(cs["Q"] @ cs["qd"])
        assert ref >= 0.0
        scale = float(np.abs(cs["Q"] * cs["qd"]).sum()) + 1e-300
        err = abs(power - ref) / scale
        worst = max(worst, err)
        assert err < 1e-12, (power, ref, cs["y"], cs["p"])
    print(f"power: worst relative error {worst:.2e}")


def test_mechanical_energy_matches(cases):
    worst = 0.0
    for cs in cases:
        E = float(D.evaluate("E", cs["q"], cs["qd"], cs["prm"]))
        Ek = dynamics.mechanical_energy(cs["y"].copy(), cs["p"].copy())
        # scale: the size of the terms being summed (V_g can nearly cancel nothing, but T,
        # V_g, V_e are all nonnegative here, so |E| itself is the scale)
        err = abs(Ek - E) / abs(E)
        worst = max(worst, err)
        assert err < 1e-12, (Ek, E, cs["y"], cs["p"])
    print(f"energy: worst relative error {worst:.2e}")


# --- Coulomb contact: the kernel's sliding rows against the derivation's --------------

@pytest.fixture(scope="module")
def sliding_cases():
    """The random states with P sliding: a slip of 1e-3 to 10 widths or of up to a metre per
    second, in a random direction (the regularised law's knee and its flat part)."""
    rng = np.random.default_rng(20261222)
    out = []
    for k in range(N_STATES):
        case = _random_case(rng)
        p, y, q = case["p"], case["y"], case["q"]
        width = p[P.SLIP_WIDTH]
        speed = width * np.exp(rng.uniform(np.log(1e-3), np.log(10.0))) if k % 2 else rng.uniform(0.0, 1.0)
        angle = rng.uniform(-np.pi, np.pi)
        slip = speed * np.array([np.cos(angle), np.sin(angle)])
        p[P.CONTACT] = P.COULOMB
        y = np.concatenate([y, slip])  # Coulomb contact's state: the slip joins it
        qd = case["qd"].copy()
        qd[:2] += slip
        qdd, F, power = D.sliding_accelerations(q, qd, case["prm"])
        J = D.evaluate("J", q, qd, case["prm"])
        slip_rate = J[:2] @ qdd + D.evaluate("Jdqd", q, qd, case["prm"]).ravel()[:2]
        assert np.all(np.abs(J[:2] @ qd - slip) <= 1e-13 * np.abs(J[:2]) @ np.abs(qd))  # the derivation's slip
        # the derivation forms the slip from q' (terms of R |omega|): its direction is good to
        # eps R |omega| / |s| only, which bounds the agreement where |s| is small
        conditioning = float(np.max(np.abs(J[:2]) @ np.abs(qd)) / max(speed, 1e-300))
        case.update(y=y, conditioning=conditioning, qd=qd, qdd=qdd, F=F, power=power, slip_rate=slip_rate,
                    kernel=dynamics.dynamics(y.copy(), p.copy()))
        out.append(case)
    return out


def test_sliding_motion_matches(sliding_cases):
    """Accelerations, slip rate, centre velocity and reaction (friction and normal) of the kernel's
    Coulomb rows agree with the derivation's saddle-point system to 1e-10 (relaxed by the
    derivation's own rounding of a small slip, 1e-16 of its conditioning), at loaded and unloaded
    states alike."""
    worst, loaded = 0.0, 0
    for cs in sliding_cases:
        udot, velocity, force, power, _, slip_rate = cs["kernel"]
        loaded += cs["F"][2] > 0.0
        for got, ref in ((udot, cs["qdd"][3:]), (velocity, cs["qd"][:3]), (force, cs["F"]),
                         (slip_rate, cs["slip_rate"])):
            err = _rel(got, ref) / (1.0 + 1e-6 * cs["conditioning"])
            worst = max(worst, err)
            assert err < RTOL, (err, got, ref, cs["y"], cs["p"])
        scale = abs(cs["power"]) + float(np.abs(cs["F"][:2]).sum() * np.abs(cs["qd"][:2]).sum()) + 1e-300
        assert abs(power - cs["power"]) <= 1e-11 * scale, (power, cs["power"])
        assert power >= -1e-12 * scale
    assert 10 <= loaded <= N_STATES - 10, loaded  # both sides of lift-off are checked
    print(f"sliding: worst relative error {worst:.2e}, {loaded} loaded states")


def test_sliding_energy_matches(sliding_cases):
    """The kernel's mechanical energy counts the slip's kinetic energy as the derivation's T does."""
    for cs in sliding_cases:
        E = float(D.evaluate("E", cs["q"], cs["qd"], cs["prm"]))
        assert abs(dynamics.mechanical_energy(cs["y"].copy(), cs["p"].copy()) - E) <= 1e-12 * abs(E)
