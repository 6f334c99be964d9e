"""Small oscillations about the pseudosteady motion (pipeline.physics.linearize).

References used here, all independent of the kernel in pipeline.physics.dynamics:

* the rigid rolling disk re-derived below with sympy by Newton-Euler about the mass
  centre (reaction force eliminated through m a_G = F - m g e_z, rolling v_G = omega x r_PG),
  linearized exactly about its steady motion. For b = 0 (centre at rest) it reduces to
  the closed form  omega^2 = (4 g / 5 R) (sin(theta) + 3 / sin(theta)),
  i.e. omega^2 = Omega^2 (3 + sin^2 theta) / 5 with Omega^2 = 4 g / (R sin theta) the
  steady spin of the contact point (Moffatt's Omega);
* the sympy derivation of tests/derivation.py (Eq. 5 as printed, the contact written as a
  constraint with multipliers): its mass matrix gives the bending mode's effective masses,
  and with theta'' = 0 added as one more constraint it gives the motion with theta held;
* the project's own integrator (DOP853, rtol 1e-10) started from the steady state
  with a small kick, with frequencies read off theta(t) and w1(t) by a sinusoid fit.
"""
import functools
import math
import os
import sys
import time

import numpy as np
import pytest
import sympy as sp
from scipy.optimize import least_squares

from pipeline import simulate
from pipeline.physics import dynamics
from pipeline.physics import parameters as P
from pipeline.physics.initial import pseudosteady_rates, rolling_velocity
from pipeline.physics.linearize import (
    Modes, conservative, free_hz, reference_frequencies, rim_held_hz, rolling_hz, small_oscillations, steady_b,
    steady_state, theta_held_parameters, wobble_frequency_track,
)
from pipeline.scene import scene_from_dict

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import derivation as D  # noqa: E402

G = 9.81
PAPER = {"E": 193e9, "rho": 7860.0, "nu": 0.3, "R": 0.5, "c": 0.01}


def make_params(E=193e9, rho=7860.0, nu=0.3, R=0.5, c=0.01, d=(0.0, 0.0, 0.0), beta=0.0):
    m = rho * c * math.pi * R ** 2
    p = np.zeros(P.N_PARAMS)
    p[P.MASS], p[P.RADIUS], p[P.GRAVITY] = m, R, G
    p[P.STIFFNESS] = 2.0 * math.pi * E * c ** 3 / (3.0 * (1.0 - nu) * R ** 2)
    p[P.DAMPING] = beta
    p[P.D1], p[P.D2], p[P.D3] = d
    p[P.SIGN_WIDTH] = 1e-5
    p[P.THETA_MIN] = 0.0
    return p


# ----------------------------------------------------------------- rigid reference (sympy)


@functools.lru_cache(maxsize=1)
def rigid_disk_linearization():
    """Numeric functions of the rigid rolling disk, from Newton-Euler about G.

    Returns ``(steady_phidot2, jacobian)``: phi'^2 of steady rolling from theta'' = 0,
    and the 4x4 Jacobian of d/dt (theta, phi', theta', psi') at the steady motion, both
    as functions of (theta, b, R, g). Derived here from scratch (thin disk,
    I1 = m R^2/4, I3 = m R^2/2).
    """
    t = sp.symbols("t")
    m, R, g, b = sp.symbols("m R g b", positive=True)
    phi, th, psi = (sp.Function(name)(t) for name in ("phi", "theta", "psi"))
    ez = sp.Matrix([0, 0, 1])
    a1 = sp.Matrix([sp.cos(phi), sp.sin(phi), 0])
    a2 = sp.Matrix([-sp.sin(phi), sp.cos(phi), 0])
    n = sp.cos(th) * ez - sp.sin(th) * a2
    om = phi.diff(t) * ez + th.diff(t) * a1 + psi.diff(t) * n
    r_pg = R * (sp.cos(th) * a2 + sp.sin(th) * ez)       # contact point -> centre
    a_g = om.cross(r_pg).diff(t)                          # rolling: v_G = omega x r_PG
    h_g = m * R ** 2 / 4 * om + m * R ** 2 / 4 * om.dot(n) * n
    force = m * a_g + m * g * ez                           # reaction at P
    euler = h_g.diff(t) - (-r_pg).cross(force)             # dH_G/dt = r_GP x F

    T, phd, thd, psd, pdd, tdd, sdd = sp.symbols("T phd thd psd pdd tdd sdd")
    euler = euler.subs({phi.diff(t, 2): pdd, th.diff(t, 2): tdd, psi.diff(t, 2): sdd})
    euler = euler.subs({phi.diff(t): phd, th.diff(t): thd, psi.diff(t): psd}).subs({phi: 0, th: T})
    euler = euler.applyfunc(sp.expand)
    acc = sp.Matrix([pdd, tdd, sdd])
    x = sp.Matrix([T, phd, thd, psd])
    coefficient = euler.jacobian(acc)
    rest = euler.subs({pdd: 0, tdd: 0, sdd: 0})
    steady = {thd: 0, psd: -phd * (b / R + sp.cos(T))}
    # theta'' = 0 at the steady point fixes phi'^2 (rest is linear in phi'^2 there).
    theta_eq = sp.expand(rest[0].subs(steady))
    phd2 = sp.solve(theta_eq.subs(phd ** 2, sp.Symbol("P2")), sp.Symbol("P2"))[0]
    args = (T, b, R, g)
    steady_phidot2 = sp.lambdify(args, phd2.subs(m, 1), "math")
    jac_terms = sp.lambdify((*args, phd), (coefficient.subs(steady).subs(m, 1),
                                           rest.jacobian(x).subs(steady).subs(m, 1)), "numpy")

    def jacobian(theta, b_, R_, g_):
        phidot = math.sqrt(steady_phidot2(theta, b_, R_, g_))
        a, d = (np.array(v, dtype=float) for v in jac_terms(theta, b_, R_, g_, phidot))
        jac = np.zeros((4, 4))
        jac[0, 2] = 1.0
        jac[1:, :] = -np.linalg.solve(a, d)                # accelerations vanish at the steady point
        return jac

    return steady_phidot2, jacobian


def rigid_wobble_hz(theta, b, R=0.5, g=G):
    """Wobble frequency of the rigid disk: lambda^2 (lambda^2 + omega^2) = char. poly."""
    jac = rigid_disk_linearization()[1](theta, b, R, g)
    # omega^2 = sum of the principal 2x2 minors (trace, c3 and det vanish).
    omega2 = sum(jac[i, i] * jac[j, j] - jac[i, j] * jac[j, i] for i in range(4) for j in range(i + 1, 4))
    assert omega2 > 0.0
    return math.sqrt(omega2) / (2.0 * math.pi)


CASES = [(20.0, 0.0), (5.0, 0.0), (60.0, 0.0), (20.0, 0.3), (10.0, 1.0), (35.0, -0.03), (3.0, 0.05)]


# ----------------------------------------------------------------- steady state


@pytest.mark.parametrize("deg, b", CASES)
def test_steady_state_is_a_fixed_point_of_the_reduced_system(deg, b):
    p = make_params()
    theta = math.radians(deg)
    y = steady_state(theta, b, p)
    assert y[P.THETA] == theta and y[P.THETADOT] == 0.0 and y[P.W1DOT] == 0.0
    assert y[P.PSIDOT] == pytest.approx(-y[P.PHIDOT] * (b / 0.5 + math.cos(theta)), rel=1e-15)
    udot = np.array(dynamics.motion(y, p)[0])
    spin = y[P.PHIDOT]
    omega_b2 = (2.0 * math.pi * rolling_hz(p)) ** 2
    sag = p[P.MASS] * G / p[P.STIFFNESS]
    np.testing.assert_allclose(udot[:3] / spin ** 2, 0.0, atol=1e-12)
    assert abs(udot[3]) / (omega_b2 * sag) < 1e-12
    if b == 0.0:
        # centre at rest: w1 is nearly the sag under the weight alone, -m g cos(theta) / (2 K_w)
        # (when the centre circles, b != 0, the inertial load changes it by tens of per cent)
        assert y[P.W1] == pytest.approx(-p[P.MASS] * G * math.cos(theta) / (2.0 * p[P.STIFFNESS]), rel=2e-2)
    # the flexible phi' is the rigid one up to the sag's share of the radius
    rigid = pseudosteady_rates(theta, b, 0.5, G)[0]
    assert spin == pytest.approx(rigid, rel=20 * sag / 0.5)


def test_rigid_limit_steady_spin_matches_the_independent_derivation():
    p = make_params(E=1e16)
    steady_phidot2 = rigid_disk_linearization()[0]
    for deg, b in CASES:
        theta = math.radians(deg)
        assert steady_state(theta, b, p)[P.PHIDOT] ** 2 == pytest.approx(steady_phidot2(theta, b, 0.5, G), rel=1e-7)


def test_steady_state_refuses_impossible_motions():
    p = make_params()
    with pytest.raises(ValueError, match="theta"):
        steady_state(0.0, 0.0, p)
    with pytest.raises(ValueError, match="theta"):
        steady_state(0.5 * math.pi, 0.0, p)
    with pytest.raises(ValueError, match="initial.b"):
        steady_state(math.radians(20), -0.5 * math.cos(math.radians(20)) / 6 - 1e-3, p)


# ----------------------------------------------------------------- eigenvalues


@pytest.mark.parametrize("deg, b", CASES)
def test_rigid_limit_wobble_matches_the_classical_rolling_disk(deg, b):
    modes = small_oscillations(math.radians(deg), b, make_params(E=1e16))
    assert modes.wobble_hz == pytest.approx(rigid_wobble_hz(math.radians(deg), b), rel=1e-6)


@pytest.mark.parametrize("deg", [2.0, 5.0, 20.0, 45.0, 80.0])
def test_spinning_in_place_has_the_closed_form_frequency(deg):
    theta = math.radians(deg)
    closed = math.sqrt(4.0 * G / (5.0 * 0.5) * (math.sin(theta) + 3.0 / math.sin(theta))) / (2.0 * math.pi)
    assert rigid_wobble_hz(theta, 0.0) == pytest.approx(closed, rel=1e-12)
    assert small_oscillations(theta, 0.0, make_params(E=1e16)).wobble_hz == pytest.approx(closed, rel=1e-6)


@pytest.mark.parametrize("deg, b", CASES)
def test_eigenvalues_are_two_zeros_and_two_undamped_pairs(deg, b):
    modes = small_oscillations(math.radians(deg), b, make_params())
    lam = modes.eigenvalues
    assert isinstance(modes, Modes) and lam.shape == (6,) and modes.stable
    scale = np.max(np.abs(lam))
    assert np.all(np.abs(lam[:2]) < 1e-9 * scale)
    for pair, hz in ((lam[2:4], modes.wobble_hz), (lam[4:6], modes.bending_hz)):
        assert np.all(np.abs(pair.real) < 1e-9 * scale)
        assert pair[0] == pytest.approx(np.conj(pair[1]), rel=1e-12)
        assert np.abs(pair[0].imag) == pytest.approx(2.0 * math.pi * hz, rel=1e-12)
    wobble_share, bending_share = modes.w1_participation
    assert wobble_share < 1e-6 < 1e-2 < bending_share
    assert modes.wobble_hz < modes.bending_hz


def test_dissipation_entries_are_ignored():
    theta = math.radians(20.0)
    quiet = small_oscillations(theta, 0.0, make_params())
    lossy = small_oscillations(theta, 0.0, make_params(d=(30.0, 3.0, 0.0), beta=100.0))
    assert lossy.wobble_hz == quiet.wobble_hz and lossy.bending_hz == quiet.bending_hz
    np.testing.assert_array_equal(conservative(make_params(d=(30.0, 3.0, 1.0), beta=100.0)), make_params())


def test_unstable_steady_motion_reports_no_wobble_frequency():
    # Nearly upright and rolling slowly in a wide circle: the classical rolling disk falls.
    theta, b = math.radians(89.0), 0.3
    jac = rigid_disk_linearization()[1](theta, b, 0.5, G)
    assert np.max(np.linalg.eigvals(jac).real) > 1.0      # the reference agrees it is unstable
    modes = small_oscillations(theta, b, make_params())
    assert not modes.stable and math.isnan(modes.wobble_hz)
    assert np.max(modes.eigenvalues.real) == pytest.approx(np.max(np.linalg.eigvals(jac).real), rel=1e-3)


# ----------------------------------------------------------------- against the integrator


def dominant_frequencies(t, x, count=2):
    """Hz of the ``count`` strongest lines of x(t): FFT peaks, then a least-squares fit
    of c + sum_k (a_k cos w_k t + b_k sin w_k t) over the frequencies (amplitudes linear)."""
    x = x - x.mean()
    spectrum = np.abs(np.fft.rfft(x * np.hanning(x.size)))
    df = 1.0 / (x.size * (t[1] - t[0]))
    peaks = [i for i in range(1, spectrum.size - 1) if spectrum[i - 1] < spectrum[i] >= spectrum[i + 1]]
    peaks = sorted(peaks, key=lambda i: -spectrum[i])[:count]
    guess = []
    for i in peaks:
        lo, mid, hi = np.log(spectrum[i - 1:i + 2])
        guess.append((i + 0.5 * (lo - hi) / (lo - 2.0 * mid + hi)) * df)
    guess = 2.0 * math.pi * np.array(guess)

    def residual(omegas):
        design = np.column_stack([np.ones_like(t)] + [f(w * t) for w in omegas for f in (np.cos, np.sin)])
        coef = np.linalg.lstsq(design, x, rcond=None)[0]
        return (design @ coef - x) / np.std(x)

    fit = least_squares(residual, guess, x_scale=guess, xtol=1e-15, ftol=1e-15, gtol=1e-15)
    assert np.max(np.abs(fit.fun)) < 1e-2                  # the two lines explain the signal
    return fit.x / (2.0 * math.pi)


def simulate_from(y, t_end=3.0, fs=2000.0, *, d1=0.0, friction_sign="smooth"):
    """Signals of the paper's disk started from state ``y``, no dissipation but the d1 moment (N m)."""
    R = PAPER["R"]
    rates = (float(y[P.PHIDOT]), float(y[P.THETADOT]), float(y[P.PSIDOT]))
    q = [float(y[P.X1]), float(y[P.Y1]), R * math.sin(y[P.THETA]), float(y[P.PHI]), float(y[P.THETA]),
         float(y[P.PSI]), float(y[P.W1])]
    qdot = [*map(float, rolling_velocity(y[P.PHI], y[P.THETA], rates, R)), *rates, float(y[P.W1DOT])]
    scene = scene_from_dict({"disk": dict(PAPER), "g": G, "dissipation": {"d": [d1, 0, 0], "beta": 0},
                             "friction": {"sign": friction_sign},
                             "initial": {"kind": "state", "q": q, "qdot": qdot}, "t_end": t_end}, name="lin")
    traj = simulate(scene, fs=fs)
    assert traj.stop_reason == "t_end"
    return traj.signals


@pytest.mark.parametrize("deg", [20.0, 5.0])
def test_simulated_wobble_and_bending_match_the_linearization(deg):
    theta = math.radians(deg)
    p = make_params()
    modes = small_oscillations(theta, 0.0, p)

    kicked = modes.state.copy()
    kicked[P.THETADOT] = 1e-3                      # wobble amplitude ~ 1e-4 rad
    s = simulate_from(kicked)
    wobble = dominant_frequencies(s["t"], s["theta"])
    assert min(wobble) == pytest.approx(modes.wobble_hz, rel=1e-4)

    kicked = modes.state.copy()
    kicked[P.W1DOT] = 5e-4                         # bending amplitude ~ 1e-6 m (sag ~ 2.5e-4 m)
    s = simulate_from(kicked)
    bending = dominant_frequencies(s["t"], s["w1"])
    assert max(bending) == pytest.approx(modes.bending_hz, rel=1e-4)
    assert min(bending) == pytest.approx(modes.wobble_hz, rel=1e-3)   # the kick shakes theta too

    # 1e-4 is tighter than the disk's flexibility shifts the wobble at 5 deg: the simulation
    # sees the flexible disk, not the rigid one.
    if deg == 5.0:
        assert abs(min(wobble) / rigid_wobble_hz(theta, 0.0) - 1.0) > 5e-4


@pytest.mark.parametrize("deg", [20.0, 5.0])
def test_simulated_stuck_bending_matches_the_theta_held_linearization(deg):
    # The exact friction law with a d1 that holds theta' = 0 throughout (the holding moment of
    # a 1e-6 m ring is ~ 2 N m): the compiled dynamics while stuck, integrated.
    modes = small_oscillations(math.radians(deg), 0.0, make_params(), hold_theta=True)
    kicked = modes.state.copy()
    kicked[P.W1DOT] = 5e-4
    s = simulate_from(kicked, t_end=1.0, d1=100.0, friction_sign="exact")
    assert np.all(s["theta"] == kicked[P.THETA]) and np.all(s["thetadot"] == 0.0)
    (bending,) = dominant_frequencies(s["t"], s["w1"], count=1)
    assert bending == pytest.approx(modes.bending_hz, rel=1e-6)


# ----------------------------------------------------------------- reference frequencies


def random_configurations(rng, p, count=4):
    """``count`` configurations q = (x1, y1, z1, phi, theta, psi, w1) of the disk on the plane, random attitude."""
    radius = p[P.RADIUS]
    for _ in range(count):
        theta = rng.uniform(0.05, 1.5)
        yield np.array([*rng.normal(size=2), radius * math.sin(theta), rng.uniform(-math.pi, math.pi), theta,
                        rng.uniform(-math.pi, math.pi), rng.normal() * 1e-3 * radius])


def derivation_prm(p):
    """The derivation's parameter list (``D.PARAM_NAMES``), conservative: no dissipation, and the
    Coulomb contact's mu and slip width at 1 (the rolling contact does not read them)."""
    return [p[P.MASS], p[P.RADIUS], G, p[P.STIFFNESS], 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0]


def hz_of(stiffness, modal_mass):
    return math.sqrt(stiffness / modal_mass) / (2.0 * math.pi)


def test_reference_frequencies_match_the_effective_masses_of_eq5():
    # M = Hessian of Eq. (5) as printed in q' (tests/derivation.py), not the closed forms.
    p = make_params()
    prm = derivation_prm(p)
    k_w = p[P.STIFFNESS]
    for q in random_configurations(np.random.default_rng(5), p):
        M = D.evaluate("M", q, np.zeros(7), prm)
        # rim held: attitude and contact fixed, r1' = 0, only w1 moves
        assert hz_of(k_w, M[6, 6]) == pytest.approx(rim_held_hz(p), rel=1e-12)
        # floating free: angles' rates held, r1' free (it moves with the bending)
        r1 = [0, 1, 2]
        free_mass = M[6, 6] - M[6, r1] @ np.linalg.solve(M[np.ix_(r1, r1)], M[r1, 6])
        assert hz_of(k_w, free_mass) == pytest.approx(free_hz(p), rel=1e-12)
        # rolling, theta free: the independent speeds u = (phi', theta', psi', w1'), q' = B u with
        # r1' from the contact; at w1 = 0 the (phi', psi') and (theta', w1') blocks decouple
        # and theta' is eliminated (the stiff limit: the bending is far faster than the spin).
        unbent = q.copy()
        unbent[6] = 0.0
        J = D.evaluate("J", unbent, np.zeros(7), prm)
        B = np.vstack([-J[:, 3:], np.eye(4)])
        mass_u = B.T @ D.evaluate("M", unbent, np.zeros(7), prm) @ B
        np.testing.assert_allclose(mass_u[np.ix_([0, 2], [1, 3])], 0.0, atol=1e-12 * p[P.MASS])
        rolling_mass = mass_u[3, 3] - mass_u[3, 1] ** 2 / mass_u[1, 1]
        assert rolling_mass / p[P.MASS] == pytest.approx(2.0 / 15.0, rel=1e-12)
        assert hz_of(k_w, rolling_mass) == pytest.approx(rolling_hz(p), rel=1e-12)


def test_paper_disk_reference_frequencies_and_their_sqrt_E_scaling():
    steel, soft = make_params(E=193e9), make_params(E=96.5e9)
    refs = reference_frequencies(steel)
    assert set(refs) == {"rim_held_hz", "free_hz", "rolling_hz"}
    assert all(type(v) is float for v in refs.values())
    assert refs == {"rim_held_hz": rim_held_hz(steel), "free_hz": free_hz(steel), "rolling_hz": rolling_hz(steel)}
    assert refs["rim_held_hz"] == pytest.approx(53.32, abs=0.005)
    assert refs["free_hz"] == pytest.approx(106.65, abs=0.005)
    assert refs["rolling_hz"] == pytest.approx(84.31, abs=0.005)
    assert refs["free_hz"] / refs["rim_held_hz"] == pytest.approx(2.0, rel=1e-15)
    assert refs["rolling_hz"] / refs["rim_held_hz"] == pytest.approx(math.sqrt(2.5), rel=1e-15)
    assert rim_held_hz(soft) == pytest.approx(37.70, abs=0.005)
    for key, value in reference_frequencies(soft).items():
        assert refs[key] / value == pytest.approx(math.sqrt(2.0), rel=1e-14)

    # the modes of the paper's disk at 20 deg: the spin raises the rolling one by 3.0e-4
    # (twice that with E halved: it goes as 1/E), it leaves the theta-held one at the rim-held value
    theta = math.radians(20.0)
    for p, shift in ((steel, 2.99e-4), (soft, 5.97e-4)):
        rolling = small_oscillations(theta, 0.0, p)
        assert rolling.bending_hz / rolling_hz(p) - 1.0 == pytest.approx(shift, rel=3e-3)
        assert 1.0 < rolling.wobble_hz < 3.0
        held = small_oscillations(theta, 0.0, p, hold_theta=True)
        assert held.bending_hz == pytest.approx(rim_held_hz(p), rel=1e-9)


@pytest.mark.parametrize("deg", [20.0, 5.0])
def test_rolling_bending_mode_tends_to_the_rolling_reference_in_the_stiff_limit(deg):
    theta = math.radians(deg)
    factors = [1.0, 1e3, 1e4, 1e5, 1e6]
    excess = []
    for factor in factors:
        p = make_params(E=193e9 * factor)
        excess.append(small_oscillations(theta, 0.0, p).bending_hz / rolling_hz(p) - 1.0)
    # the spin's share, ~ (phi' / omega_b)^2, falls as 1/E: 3.0e-4 at 20 deg, 1.43e-3 at 5 deg
    # for the paper's steel, 3e-10 and 1.4e-9 at 1e6 x E
    assert 0.0 < excess[-1] < 2e-9
    scaled = np.array(excess) * np.array(factors)
    np.testing.assert_allclose(scaled, scaled[0], rtol=1e-2)
    assert scaled[0] == pytest.approx(2.99e-4 if deg == 20.0 else 1.43e-3, rel=1e-2)


# ----------------------------------------------------------------- theta held


@pytest.mark.parametrize("deg, b", CASES)
def test_theta_held_eigenvalues_are_two_zeros_and_one_undamped_pair(deg, b):
    p = make_params()
    modes = small_oscillations(math.radians(deg), b, p, hold_theta=True)
    lam = modes.eigenvalues
    assert modes.theta_held and modes.stable and lam.shape == (4,) and modes.jacobian.shape == (4, 4)
    assert math.isnan(modes.wobble_hz) and math.isnan(modes.w1_participation[0])
    scale = np.max(np.abs(lam))
    assert np.all(np.abs(lam[:2]) < 1e-9 * scale)
    assert np.all(np.abs(lam[2:].real) < 1e-9 * scale)
    assert lam[2] == pytest.approx(np.conj(lam[3]), rel=1e-12)
    assert np.abs(lam[2].imag) == pytest.approx(2.0 * math.pi * modes.bending_hz, rel=1e-12)
    assert modes.w1_participation[1] > 0.99
    # the steady motion of the free case needs no holding moment (d1 = 1 N m: hold is in N m)
    hold = dynamics.holding_ratio(modes.state, theta_held_parameters(p))
    assert abs(hold) < 1e-12 * p[P.MASS] * G * p[P.RADIUS]
    # the same steady state as with theta free
    np.testing.assert_array_equal(modes.state, small_oscillations(math.radians(deg), b, p).state)


def derivation_theta_held_rhs(x, theta, p):
    """(w1', phi'', psi'', w1'') of x = (w1, phi', psi', w1') from the sympy derivation, theta' = 0
    held by one more constraint, theta'' = 0 (its multiplier the holding moment)."""
    prm = derivation_prm(p)
    w1, dphi, dpsi, dw = x
    q = np.array([0.0, 0.0, p[P.RADIUS] * math.sin(theta), 0.0, theta, 0.0, w1])
    u = np.array([dphi, 0.0, dpsi, dw])
    qd = np.concatenate([D.rolling_velocity(q, u, prm), u])
    held = np.eye(7)[4]
    K = np.zeros((11, 11))
    K[:7, :7] = D.evaluate("M", q, qd, prm)
    K[:7, 7:10] = -D.evaluate("J", q, qd, prm).T
    K[7:10, :7] = D.evaluate("J", q, qd, prm)
    K[:7, 10], K[10, :7] = -held, held
    load = -D.evaluate("c", q, qd, prm).ravel() - D.evaluate("dV", q, qd, prm).ravel()
    qdd = np.linalg.solve(K, np.concatenate([load, -D.evaluate("Jdqd", q, qd, prm).ravel(), [0.0]]))[:7]
    return np.array([dw, qdd[3], qdd[5], qdd[6]])


@pytest.mark.parametrize("deg, b", [(20.0, 0.0), (5.0, 0.0), (20.0, 0.3)])
def test_theta_held_bending_matches_the_independent_derivation(deg, b):
    theta = math.radians(deg)
    p = make_params()
    modes = small_oscillations(theta, b, p, hold_theta=True)
    x0 = modes.state[[P.W1, P.PHIDOT, P.PSIDOT, P.W1DOT]]
    np.testing.assert_allclose(derivation_theta_held_rhs(x0, theta, p), 0.0, atol=1e-9)
    sag = abs(x0[0])
    steps = 1e-3 * np.array([sag, x0[1], x0[1], sag * 2.0 * math.pi * rim_held_hz(p)])
    jac = np.empty((4, 4))
    for j in range(4):
        dx = np.zeros(4)
        dx[j] = steps[j]
        jac[:, j] = (derivation_theta_held_rhs(x0 + dx, theta, p)
                     - derivation_theta_held_rhs(x0 - dx, theta, p)) / (2.0 * steps[j])
    hz = np.max(np.abs(np.linalg.eigvals(jac).imag)) / (2.0 * math.pi)
    assert hz == pytest.approx(modes.bending_hz, rel=1e-9)


@pytest.mark.parametrize("deg, b", CASES)
def test_theta_held_bending_has_the_closed_form_of_the_stuck_equations(deg, b):
    # Rows (phi'', psi'', w1'') of the equations with theta'' = 0, linearized: w1' drives phi'', psi''
    # and phi', psi' drive w1'', so omega^2 = 3 K_w/m - 6 w1 s (R omega_n - s w1) / (3 R^2 + 2 w1^2),
    # s = phi' sin(theta) = |omega x n|, omega_n = phi' cos(theta) + psi' the spin about the normal:
    # the spin's centrifugal softening, -s^2, is cancelled by the gyroscopic coupling to within
    # O(w1 / R). At b = 0 (omega_n = 0) the shift is 2e-11, else ~1e-8 of the rim-held value.
    for E in (193e9, 96.5e9):
        p = make_params(E=E)
        modes = small_oscillations(math.radians(deg), b, p, hold_theta=True)
        y = modes.state
        radius, w1 = p[P.RADIUS], y[P.W1]
        s = y[P.PHIDOT] * math.sin(y[P.THETA])
        omega_n = y[P.PHIDOT] * math.cos(y[P.THETA]) + y[P.PSIDOT]
        omega2 = 3.0 * p[P.STIFFNESS] / p[P.MASS] - 6.0 * w1 * s * (radius * omega_n - s * w1) / (
            3.0 * radius ** 2 + 2.0 * w1 ** 2)
        assert modes.bending_hz == pytest.approx(math.sqrt(omega2) / (2.0 * math.pi), rel=1e-11)
        assert modes.bending_hz == pytest.approx(rim_held_hz(p), rel=2e-7)


@pytest.mark.parametrize("deg", [20.0, 5.0])
def test_theta_held_bending_tends_to_the_rim_held_reference_in_the_stiff_limit(deg):
    theta = math.radians(deg)
    for factor in (1.0, 1e3, 1e6):
        p = make_params(E=193e9 * factor)
        held = small_oscillations(theta, 0.3, p, hold_theta=True).bending_hz
        # the O(w1/R) shift at b != 0 falls as 1/E: ~1e-8 at the paper's steel
        assert abs(held / rim_held_hz(p) - 1.0) < 2e-8 / factor + 1e-12


# ----------------------------------------------------------------- track


def test_track_follows_small_oscillations_and_is_fast():
    p = make_params(d=(30.0, 3.0, 0.0), beta=100.0)
    theta = np.radians(np.linspace(20.0, 2.0, 200))
    b = np.linspace(0.0, 0.2, 200)
    phidot = np.array([steady_state(th, bb, p)[P.PHIDOT] for th, bb in zip(theta, b)])
    wobble_frequency_track(theta[:2], phidot[:2], p)      # warm up
    tick = time.perf_counter()
    wobble, bending = wobble_frequency_track(theta, phidot, p)
    elapsed = time.perf_counter() - tick
    assert elapsed < 1.0
    b_rigid = steady_b(theta, phidot, 0.5, G)
    np.testing.assert_allclose(b_rigid, b, atol=1e-3 * 0.5)
    for i in (0, 57, 199):
        same = small_oscillations(theta[i], b_rigid[i], p)
        assert (wobble[i], bending[i]) == (same.wobble_hz, same.bending_hz)
        # b from the rigid relation differs from the flexible disk's own b by ~ (sag / R) x phi'-terms
        modes = small_oscillations(theta[i], b[i], p)
        assert wobble[i] == pytest.approx(modes.wobble_hz, rel=1e-3)
        assert bending[i] == pytest.approx(modes.bending_hz, rel=1e-4)
    given_b, _ = wobble_frequency_track(theta[:5], phidot[:5], p, b=b[:5])
    np.testing.assert_array_equal(given_b, [small_oscillations(th, bb, p).wobble_hz for th, bb in zip(theta[:5], b[:5])])


def test_track_with_theta_held_reports_the_stuck_bending_mode_and_no_wobble():
    p = make_params(d=(30.0, 3.0, 0.0), beta=100.0)
    theta = np.radians([20.0, 5.0, 0.0])
    phidot = np.array([15.0, 30.0, 15.0])
    wobble, bending = wobble_frequency_track(theta, phidot, p, hold_theta=True)
    assert np.all(np.isnan(wobble)) and math.isnan(bending[2])
    b = steady_b(theta[:2], phidot[:2], 0.5, G)
    for i in range(2):
        assert bending[i] == small_oscillations(theta[i], b[i], p, hold_theta=True).bending_hz


def test_track_marks_samples_without_a_steady_motion():
    p = make_params()
    wobble, bending = wobble_frequency_track([math.radians(20), 0.0, math.radians(20), math.nan],
                                             [15.0, 15.0, 0.0, 15.0], p)
    assert np.isfinite(wobble[0]) and np.isfinite(bending[0])
    assert np.all(np.isnan(wobble[1:])) and np.all(np.isnan(bending[1:]))
