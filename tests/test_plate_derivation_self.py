"""Self-checks of the N-mode plate derivation (tests/plate_derivation.py).

* One undeflecting member (n = 0, W = 0, a = m/2, c = m/3) is the one-mode model of
  tests/derivation.py.
* Energy: dE/dt = M . omega - beta sum q_k'^2 along the accelerations (complex-step
  derivatives of E = T + V), with three deflecting members (free-plate-like, a = 0; with the
  couple and damping, the axisymmetric one also carries a != 0).
* Rolling at the acceleration level: d/dt (J(q, gamma*(q)) q') = 0 along the motion, by
  five-point central differences with gamma* found afresh by Newton at each time.
* Rigid limit: with no members, and with members of huge modal mass at q = q' = 0, the rigid
  disk of tests/derivation.py (its w1 row and column dropped). A huge K alone would not do:
  at q = 0 the modal force K q vanishes whatever K, and a rim that deflects couples the modes'
  accelerations to the rigid ones through the contact.
"""
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import derivation as D  # noqa: E402
import plate_derivation as PD  # noqa: E402

N_STATES = 6
G = 9.81


def _rel(a, b):
    a = np.atleast_1d(np.asarray(a, dtype=float))
    b = np.atleast_1d(np.asarray(b, dtype=float))
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def _disk(rng):
    return dict(m=rng.uniform(10.0, 100.0), R=rng.uniform(0.05, 0.5), g=G)


def _motion(rng, theta_range):
    angles = [rng.uniform(-np.pi, np.pi), rng.uniform(*theta_range), rng.uniform(-np.pi, np.pi)]
    rates = rng.choice([-1.0, 1.0], 3) * rng.uniform(1.0, 10.0, 3)
    return angles, rates


def _free_plate(rng, disk):
    """Three free-plate-like members (a = 0): the axisymmetric mode and the two n = 2 ones."""
    m = disk["m"]
    W0, W2 = rng.uniform(0.5, 2.0, 2) * rng.choice([-1.0, 1.0], 2)
    c0, c2 = rng.uniform(0.05, 0.5, 2) * m
    K0, K2 = rng.uniform(1e4, 1e6, 2)
    return [(0, "cos", W0, 0.0, c0, K0), (2, "cos", W2, 0.0, c2, K2), (2, "sin", W2, 0.0, c2, K2)]


def _plate_case(rng, forced=False):
    """A disk with :func:`_free_plate` members at a random rolling state (q_k W_k ~ 1e-3 R).

    ``forced`` adds a couple, modal damping and a != 0 to the axisymmetric member.
    """
    disk = _disk(rng)
    members = _free_plate(rng, disk)
    if forced:
        n, trig, W, _, c, K = members[0]
        members[0] = (n, trig, W, rng.uniform(-0.5, 0.5) * np.sqrt(disk["m"] * c), c, K)
    beta = rng.uniform(1.0, 100.0) if forced else 0.0
    couple = rng.normal(size=3) * disk["m"] * G * disk["R"] * 0.1 if forced else np.zeros(3)
    angles, rates = _motion(rng, (0.2, 0.6))
    modal = rng.normal(size=3) * 1e-3 * disk["R"] / np.array([abs(W) for _, _, W, *_ in members])
    modal_rates = rng.normal(size=3) * 1e-2 * disk["R"]
    r = PD.accelerations(angles, rates, modal, modal_rates, beta=beta, M=couple, members=members, **disk)
    q, qd, qdd = _full_state(r, angles, rates, modal, modal_rates)
    prm = PD.parameters(beta=beta, M=couple, members=members, **disk)
    return dict(members=members, prm=prm, beta=beta, couple=couple, angles=angles, rates=rates,
                modal_rates=modal_rates, result=r, q=q, qd=qd, qdd=qdd)


def _one_mode_prm(disk, Kw, beta):
    """tests/derivation.py's parameters: no dissipation but beta (d_i = delta = mu_air = 0)."""
    values = dict(disk, Kw=Kw, beta=beta, d1=0.0, d2=0.0, d3=0.0, width=1.0, delta=0.0, mu_air=0.0,
                  mu=0.5, slip_width=1e-3)
    return np.array([values[k] for k in D.PARAM_NAMES])


def _one_mode_state(angles, rates, w1, w1d, prm):
    phi, theta, psi = angles
    q = np.array([0.0, 0.0, prm[1] * np.sin(theta), phi, theta, psi, w1])
    u = np.array([*rates, w1d])
    return q, np.concatenate([D.rolling_velocity(q, u, prm), u])


def _full_state(r, angles, rates, modal, modal_rates):
    """(q, q', q'') of the plate model from an :func:`PD.accelerations` result."""
    q = np.array([0.0, 0.0, r["z1"], *angles, *modal])
    qd = np.array([*r["velocity"], *rates, *modal_rates])
    qdd = np.array([*r["translational"], *r["angular"], *r["modal"]])
    return q, qd, qdd


def test_one_undeflecting_member_is_the_one_mode_model():
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(N_STATES):
        disk = _disk(rng)
        Kw, beta = rng.uniform(1e4, 1e7), rng.uniform(0.0, 100.0)
        angles, rates = _motion(rng, (0.1, 1.4))
        w1, w1d = rng.normal() * 1e-4 * disk["R"], rng.normal() * 1e-3
        r = PD.accelerations(angles, rates, [w1], [w1d], beta=beta, M=np.zeros(3),
                             members=[(0, "cos", 0.0, disk["m"] / 2, disk["m"] / 3, Kw)], **disk)
        prm = _one_mode_prm(disk, Kw, beta)
        q, qd = _one_mode_state(angles, rates, w1, w1d, prm)
        qdd, F, _ = D.accelerations(q, qd, prm)
        assert r["gamma"] == pytest.approx(-np.pi / 2 - angles[2], rel=0, abs=1e-14)
        diffs = [_rel(r["angular"], qdd[3:6]), _rel(r["modal"], qdd[6:]), _rel(r["translational"], qdd[:3]),
                 _rel(r["force"], F), _rel(r["z1"], q[2]), _rel(r["velocity"], qd[:3]),
                 _rel(r["energy"], D.evaluate("E", q, qd, prm))]
        worst = max(worst, *diffs)
    print(f"one-mode model: worst relative difference {worst:.2e}")
    assert worst < 1e-9


def _energy_rate_terms(members, prm, q, qd, qdd):
    """The terms dE/dq_j q_j' and dE/dq'_j q_j'', each by a complex step."""
    E = PD.compiled(PD.signature(members))["E"]
    step = 1e-30
    terms = []
    for j in range(len(q)):
        e = np.zeros(len(q))
        e[j] = step
        terms.append(np.imag(E(list(q + 1j * e), list(qd), prm)) / step * qd[j])
        terms.append(np.imag(E(list(q), list(qd + 1j * e), prm)) / step * qdd[j])
    return np.array(terms)


@pytest.mark.parametrize("forced", [False, True], ids=["conservative", "couple_and_damping"])
def test_energy_balance(forced):
    rng = np.random.default_rng(2 + forced)
    worst = 0.0
    for _ in range(N_STATES):
        cs = _plate_case(rng, forced)
        terms = _energy_rate_terms(cs["members"], cs["prm"], cs["q"], cs["qd"], cs["qdd"])
        (phi, theta, _), rates = cs["angles"], cs["rates"]
        normal = np.array([np.sin(theta) * np.sin(phi), -np.sin(theta) * np.cos(phi), np.cos(theta)])
        omega = rates[0] * np.array([0.0, 0.0, 1.0]) + rates[1] * np.array([np.cos(phi), np.sin(phi), 0.0]) \
            + rates[2] * normal
        power = cs["couple"] @ omega - cs["beta"] * cs["modal_rates"] @ cs["modal_rates"]
        worst = max(worst, abs(terms.sum() - power) / (np.abs(terms).sum() + abs(power)))
    print(f"energy balance ({'forced' if forced else 'conservative'}): worst relative residual {worst:.2e}")
    assert worst < 1e-9


def test_rolling_holds_at_the_acceleration_level():
    rng = np.random.default_rng(4)
    dt = 1e-5
    worst = 0.0
    for _ in range(N_STATES):
        cs = _plate_case(rng)
        q, qd, qdd, prm = cs["q"], cs["qd"], cs["qdd"], cs["prm"]
        sig = PD.signature(cs["members"])
        J = PD.compiled(sig)["J"]

        def contact_velocity(t):
            qt, qdt = q + qd * t + qdd * t ** 2 / 2, qd + qdd * t
            gamma = PD.contact_angle(qt, prm, sig)
            return np.array(J(list(qt), gamma, prm), dtype=float) @ qdt

        v = {k: contact_velocity(k * dt) for k in (-2, -1, 1, 2)}
        rate = (v[-2] - 8 * v[-1] + 8 * v[1] - v[2]) / (12 * dt)
        scale = np.linalg.norm(np.array(J(list(q), cs["result"]["gamma"], prm), dtype=float) @ qdd)
        worst = max(worst, np.linalg.norm(rate) / scale)
    print(f"d/dt (J q') along the motion: worst relative residual {worst:.2e}")
    assert worst < 1e-9


def test_rigid_limit():
    rng = np.random.default_rng(5)
    worst_bare, worst_heavy = 0.0, 0.0
    for _ in range(N_STATES):
        disk = _disk(rng)
        angles, rates = _motion(rng, (0.1, 1.4))
        prm = _one_mode_prm(disk, Kw=1.0, beta=0.0)
        q, qd = _one_mode_state(angles, rates, 0.0, 0.0, prm)
        Mm, J = D.evaluate("M", q, qd, prm), D.evaluate("J", q, qd, prm)
        c, dV, kappa = (D.evaluate(k, q, qd, prm).ravel() for k in ("c", "dV", "Jdqd"))
        S = np.zeros((9, 9))
        S[:6, :6], S[:6, 6:], S[6:, :6] = Mm[:6, :6], -J[:, :6].T, J[:, :6]
        rigid = np.linalg.solve(S, np.concatenate([-c[:6] - dV[:6], -kappa]))
        bare = PD.accelerations(angles, rates, [], [], beta=0.0, M=np.zeros(3), members=[], **disk)
        heavy = [(n, trig, W, 0.3 * disk["m"], 1e10 * disk["m"], 1e12) for n, trig, W, *_ in _free_plate(rng, disk)]
        r = PD.accelerations(angles, rates, np.zeros(3), np.zeros(3), beta=0.0, M=np.zeros(3), members=heavy, **disk)
        worst_bare = max(worst_bare, _rel(bare["angular"], rigid[3:6]), _rel(bare["force"], rigid[6:]))
        worst_heavy = max(worst_heavy, _rel(r["angular"], rigid[3:6]), _rel(r["force"], rigid[6:]))
    print(f"rigid limit: no members {worst_bare:.2e}, modal mass 1e10 m {worst_heavy:.2e}")
    assert worst_bare < 1e-12
    assert worst_heavy < 1e-9
