"""The adaptive loop (DOP853, Rodas5P, auto) on problems with known solutions; no disk physics."""
import math

import numba
import numpy as np
import pytest

from pipeline.integrate import rk


@numba.njit(cache=True)
def oscillator(t, y, p, dydt):
    dydt[0] = y[1]
    dydt[1] = -p[0] * p[0] * y[0]


@numba.njit(cache=True)
def below_half(t, y, dydt, p, g):
    g[0] = y[0] - p[1]


@numba.njit(cache=True)
def blow_up(t, y, p, dydt):
    dydt[0] = y[0] * y[0]  # y = 1 / (1 - t): singular at t = 1


@numba.njit(cache=True)
def never(t, y, dydt, p, g):
    g[0] = 1.0


@numba.njit(cache=True)
def falls_faster(t, y, dydt, p, g):
    g[0] = dydt[0] + p[1]  # y' below -p1: an event on the rates


oscillator_loop = rk.compile_loop("test_oscillator", rhs=oscillator, events=below_half, n_events=1)
rate_event_loop = rk.compile_loop("test_rate_event", rhs=oscillator, events=falls_faster, n_events=1)
blow_up_loop = rk.compile_loop("test_blow_up", rhs=blow_up, events=never, n_events=1)

OMEGA = 2 * math.pi * 3.0


def run_oscillator(rtol, *, threshold=-2.0, t_end=10.0, dt=0.01, max_steps=10**6, method="dop853", atol=None):
    y = np.array([1.0, 0.0])
    n = int(round(t_end / dt)) + 1
    Y = np.full((n, 2), np.nan)
    stats = np.zeros(rk.N_STATS, np.int64)
    atol = np.full(2, rtol) if atol is None else atol
    status, t, h, k = oscillator_loop(0.0, y, 0.0, t_end, np.array([OMEGA, threshold]), rtol,
                                      atol, dt, 0, Y, max_steps, stats, rk.new_carry(method))
    return status, t, k, Y, stats, y


@pytest.mark.parametrize("rtol", [1e-6, 1e-9, 1e-12])
def test_dense_output_matches_exact_solution(rtol):
    status, t, k, Y, stats, _ = run_oscillator(rtol)
    assert status == rk.FINISHED and t == 10.0 and k == Y.shape[0]
    tt = np.arange(k) * 0.01
    err = np.max(np.abs(Y[:, 0] - np.cos(OMEGA * tt)))
    assert err < 300 * rtol  # global error over 30 periods
    assert stats[2] <= 1 + 1 + stats[0] * 15 + stats[1] * 12  # start + step selection + stages (+ dense)
    assert stats[2] >= 1 + 1 + stats[0] * 12 + stats[1] * 12


def test_error_falls_with_tolerance_at_eighth_order():
    errs = []
    for rtol in (1e-5, 1e-7, 1e-9):
        _, _, k, Y, stats, _ = run_oscillator(rtol)
        errs.append(np.max(np.abs(Y[:k, 0] - np.cos(OMEGA * np.arange(k) * 0.01))))
    assert errs[0] > errs[1] > errs[2]


def test_an_error_estimate_that_swings_with_the_phase_costs_few_rejections():
    """Only the position counts (the velocity's atol is huge): the estimate swings with the phase.

    Hairer's controller alone rejects 21-55% of the steps at these tolerances; with the next step
    no larger than the last proposal, 0-11%.
    """
    steps = rejected = 0
    for rtol in (1e-6, 1e-8, 1e-10):
        status, _, k, Y, stats, _ = run_oscillator(rtol, atol=np.array([rtol, 1e3]))
        assert status == rk.FINISHED
        assert np.max(np.abs(Y[:k, 0] - np.cos(OMEGA * np.arange(k) * 0.01))) < 100 * rtol  # over 30 periods
        steps += stats[0]
        rejected += stats[1]
    assert rejected < 0.06 * steps


def test_output_does_not_depend_on_chunking():
    _, _, _, whole, _, _ = run_oscillator(1e-10)
    y = np.array([1.0, 0.0])
    Y = np.full_like(whole, np.nan)
    stats = np.zeros(rk.N_STATS, np.int64)
    carry = rk.new_carry("dop853")
    t, h, k, status = 0.0, 0.0, 0, rk.PAUSED
    while status == rk.PAUSED:
        status, t, h, k = oscillator_loop(t, y, h, 10.0, np.array([OMEGA, -2.0]), 1e-10, np.full(2, 1e-10),
                                          0.01, k, Y, 7, stats, carry)
    assert status == rk.FINISHED
    np.testing.assert_array_equal(Y, whole)


def test_event_is_located_on_the_interpolant():
    status, t, k, Y, stats, y = run_oscillator(1e-10, threshold=0.5)
    assert status == rk.EVENT0
    assert t == pytest.approx(math.acos(0.5) / OMEGA, abs=1e-10)
    assert y[0] == pytest.approx(0.5, abs=1e-9)
    assert k == int(t / 0.01) + 1 and np.all(np.isfinite(Y[:k])) and np.all(np.isnan(Y[k:]))
    # the locating evaluations, beyond the start, the step selection and the steps' stages (every
    # step, ~0.011 s, holds a sample: dense output for each): Illinois takes 10, bisection to the
    # last bit took 51
    locating = stats[2] - (2 + 12 * (stats[0] + stats[1]) + 3 * stats[0])
    assert 1 <= locating <= 12


def test_an_event_on_the_rates_is_located_on_them():
    """events get the rates, at the step ends and at the interpolant's points while locating."""
    y = np.array([1.0, 0.0])
    Y = np.full((101, 2), np.nan)
    stats = np.zeros(rk.N_STATS, np.int64)
    status, t, _, _ = rate_event_loop(0.0, y, 0.0, 1.0, np.array([OMEGA, OMEGA / 2]), 1e-10, np.full(2, 1e-10),
                                      0.01, 0, Y, 10**6, stats, rk.new_carry("dop853"))
    assert status == rk.EVENT0
    assert t == pytest.approx(math.asin(0.5) / OMEGA, abs=1e-12)  # y' = -OMEGA sin(OMEGA t) = -OMEGA / 2


def test_singularity_ends_with_step_collapse_and_keeps_samples():
    y = np.array([1.0])
    Y = np.full((201, 1), np.nan)
    stats = np.zeros(rk.N_STATS, np.int64)
    status, t, h, k = blow_up_loop(0.0, y, 0.0, 2.0, np.zeros(1), 1e-8, np.full(1, 1e-8), 0.01, 0, Y, 10**6, stats,
                                   rk.new_carry("dop853"))
    assert status in (rk.STEP_COLLAPSE, rk.NONFINITE)
    assert t == pytest.approx(1.0, abs=1e-3)
    tt = np.arange(k) * 0.01
    regular = tt < 0.995
    assert np.count_nonzero(regular) == 100
    np.testing.assert_allclose(Y[:k][regular, 0], 1 / (1 - tt[regular]), rtol=1e-5)


def test_pauses_after_max_steps():
    status, t, k, *_ = run_oscillator(1e-8, max_steps=5)
    assert status == rk.PAUSED and 0 < t < 10.0


# ----------------------------------------------------------------------------- Rodas5P and the switch


@numba.njit(cache=True)
def prothero_robinson(t, y, p, dydt):
    """y' = lam (y - sin s) + cos s, s' = 1: solution y = sin s, stiff for lam << 0 (autonomous form)."""
    dydt[0] = p[0] * (y[0] - math.sin(y[1])) + math.cos(y[1])
    dydt[1] = 1.0


@numba.njit(cache=True)
def stiff_zone(t, y, p, dydt):
    """y' = -k(s) (y - sin s) + cos s, k = 1 + p0 exp(-((s - 1.5) / 0.2)^2): stiff near s = 1.5."""
    k = 1.0 + p[0] * math.exp(-(((y[1] - 1.5) / 0.2) ** 2))
    dydt[0] = -k * (y[0] - math.sin(y[1])) + math.cos(y[1])
    dydt[1] = 1.0


prothero_loop = rk.compile_loop("test_prothero_robinson", rhs=prothero_robinson, events=never, n_events=1)
zone_loop = rk.compile_loop("test_stiff_zone", rhs=stiff_zone, events=never, n_events=1)


def run_sine(loop, lam, method, *, rtol=1e-8, t_end=3.0, dt=0.01, chunk=10**7):
    y = np.array([0.0, 0.0])
    Y = np.full((int(round(t_end / dt)) + 1, 2), np.nan)
    stats = np.zeros(rk.N_STATS, np.int64)
    carry = rk.new_carry(method)
    t, h, k, status = 0.0, 0.0, 0, rk.PAUSED
    while status == rk.PAUSED:
        status, t, h, k = loop(t, y, h, t_end, np.array([lam]), rtol, np.full(2, rtol), dt, k, Y, chunk,
                               stats, carry)
    assert status == rk.FINISHED and k == Y.shape[0]
    return Y, stats, y


def test_rodas5p_stability_function_is_fifth_order_and_l_stable():
    from pipeline.integrate.tableaus import RA, RC, RODAS_GAMMA, RODAS_STAGES

    def R(z):  # one step of y' = z y with h = 1 and the exact Jacobian
        U = np.zeros(RODAS_STAGES)
        for i in range(RODAS_STAGES):
            U[i] = (z * (1 + RA[i, :i] @ U[:i]) + RC[i, :i] @ U[:i]) / (1 / RODAS_GAMMA - z)
        return 1 + RA[-1, :-1] @ U[:-1] + U[-1]

    errors = [abs(R(z) - math.exp(z)) for z in (0.2, 0.1)]
    assert errors[0] / errors[1] > 2 ** 6 - 4  # local error O(z^6): order 5
    assert abs(R(-1e9)) < 1e-6  # L-stable: the stiff limit is damped


def test_lu_matches_numpy_solve():
    from pipeline.integrate.linalg import lu_factor, lu_solve
    rng = np.random.default_rng(3)
    for n in (1, 4, 11):
        M = rng.normal(size=(n, n))
        b = rng.normal(size=n)
        W, piv, x = M.copy(), np.empty(n, np.int64), b.copy()
        assert lu_factor(W, piv)
        lu_solve(W, piv, x)
        np.testing.assert_allclose(x, np.linalg.solve(M, b), rtol=1e-10, atol=1e-12)
    assert not lu_factor(np.zeros((3, 3)), np.empty(3, np.int64))


def test_shifted_solve_on_the_active_block_matches_the_full_system():
    """(shift I - J) x = b with J zero outside the active columns: LU on the active block,
    the passive states by substitution, equal to numpy's solve of the full 11 x 11 system."""
    from pipeline.integrate.linalg import factor_shifted, solve_shifted
    from pipeline.integrate.rk import passive_states
    rng = np.random.default_rng(5)
    n, active = 11, np.array([2, 3, 5, 6, 7, 8, 9], dtype=np.int64)
    passive = passive_states(active, n)
    assert passive.tolist() == [0, 1, 4, 10]
    J = rng.normal(size=(n, active.size))  # J[i, c] = d f_i / d y_active[c]
    full = np.zeros((n, n))
    full[:, active] = J
    shift, b = 3.7, rng.normal(size=n)
    W, piv, x, scratch = np.empty((7, 7)), np.empty(7, np.int64), b.copy(), np.empty(7)
    assert factor_shifted(J, active, shift, W, piv)
    solve_shifted(W, piv, J, active, passive, shift, x, scratch)
    np.testing.assert_allclose(x, np.linalg.solve(shift * np.eye(n) - full, b), rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("rtol", [1e-6, 1e-9])
def test_rodas5p_solves_the_oscillator(rtol):
    status, t, k, Y, stats, _ = run_oscillator(rtol, method="rodas5p")
    assert status == rk.FINISHED and stats[3] == stats[0] and stats[4] == 0
    err = np.max(np.abs(Y[:k, 0] - np.cos(OMEGA * np.arange(k) * 0.01)))
    assert err < 3000 * rtol  # cubic Hermite samples between steps, over 30 periods


def test_rodas5p_error_falls_at_high_order():
    errs, steps = [], []
    for rtol in (1e-5, 1e-7, 1e-9):
        _, _, k, Y, stats, y = run_oscillator(rtol, method="rodas5p", dt=10.0)
        errs.append(abs(y[0] - math.cos(OMEGA * 10.0)))
        steps.append(stats[0])
    assert errs[0] > 10 * errs[1] > 100 * errs[2]
    assert steps[2] / steps[0] < 1e4 ** (1 / 4.5)  # 1e4 x tighter: 1e4^(1/5) = 6.3 more steps at order 5


def test_auto_switches_to_rodas5p_on_a_stiff_problem():
    tt = np.arange(301) * 0.01
    Y_auto, s_auto, y_auto = run_sine(prothero_loop, -1e6, "auto")
    Y_dop, s_dop, y_dop = run_sine(prothero_loop, -1e6, "dop853")
    for y in (y_auto, y_dop):
        assert y[0] == pytest.approx(math.sin(3.0), abs=1e-8)
    np.testing.assert_allclose(Y_dop[:, 0], np.sin(tt), atol=1e-6)
    # Rodas5P steps of ~0.4 s: the samples in between carry its 4th-order interpolant's error
    np.testing.assert_allclose(Y_auto[:, 0], np.sin(tt), atol=(0.4 ** 5) / 20)
    assert s_auto[4] >= 1 and s_auto[3] > 0.5 * s_auto[0]  # it switched, and stayed
    assert s_auto[2] < s_dop[2] / 1000  # 1e6 x 3 s over DOP853's stability limit: ~5e5 steps


def test_auto_goes_back_to_dop853_when_the_stiffness_ends():
    tt = np.arange(401) * 0.01
    Y, stats, _ = run_sine(zone_loop, 1e5, "auto", t_end=4.0)
    np.testing.assert_allclose(Y[:, 0], np.sin(tt), atol=1e-6)
    assert stats[4] == 2  # in and out of the stiff window
    _, dop, _ = run_sine(zone_loop, 1e5, "dop853", t_end=4.0)
    assert stats[2] < dop[2] / 10


def test_auto_output_does_not_depend_on_chunking():
    whole, _, _ = run_sine(zone_loop, 1e5, "auto", t_end=4.0)
    chunked, _, _ = run_sine(zone_loop, 1e5, "auto", t_end=4.0, chunk=3)
    np.testing.assert_array_equal(chunked, whole)


@numba.njit(cache=True)
def prothero_with_integral(t, y, p, dydt):
    """Prothero-Robinson plus z' = y: z enters no rate, so its Jacobian column is zero."""
    prothero_robinson(t, y, p, dydt)
    dydt[2] = y[0]


def test_declared_jacobian_columns_skip_the_zero_ones():
    runs = {}
    for columns in (np.zeros(0, np.int64), np.array([0, 1], np.int64)):
        loop = rk.compile_loop("test_integral", rhs=prothero_with_integral, events=never,
                               n_events=1, jacobian_columns=columns)
        y = np.zeros(3)
        stats = np.zeros(rk.N_STATS, np.int64)
        loop(0.0, y, 0.0, 3.0, np.array([-1e6]), 1e-9, np.full(3, 1e-9), 1.0, 0, np.empty((4, 3)), 10**7,
             stats, rk.new_carry("rodas5p"))
        runs[len(columns)] = (y, stats)
    (y_all, s_all), (y_two, s_two) = runs[0], runs[2]
    np.testing.assert_allclose(y_two, y_all, rtol=1e-12, atol=1e-14)
    assert y_two[2] == pytest.approx(1.0 - math.cos(3.0), abs=1e-8)
    assert s_two[0] == s_all[0] and s_all[2] - s_two[2] == s_all[0]  # one column fewer per Jacobian (per step)


def test_a_sample_buffer_of_the_wrong_width_is_refused_before_anything_is_written():
    """The loop proper checks no bound (it runs without numba's runtime): its wrapper checks the shapes."""
    Y = np.full((11, 1), 7.0)
    stats = np.zeros(rk.N_STATS, np.int64)
    with pytest.raises(ValueError, match="rows of Y"):
        oscillator_loop(0.0, np.array([1.0, 0.0]), 0.0, 0.1, np.array([OMEGA, -2.0]), 1e-8, np.full(2, 1e-8),
                        0.01, 0, Y, 10**6, stats, rk.new_carry("dop853"))
    with pytest.raises(ValueError, match="carry"):
        oscillator_loop(0.0, np.array([1.0, 0.0]), 0.0, 0.1, np.array([OMEGA, -2.0]), 1e-8, np.full(2, 1e-8),
                        0.01, 0, np.empty((11, 2)), 10**6, stats, np.zeros(3))
    assert np.all(Y == 7.0) and not stats.any()


def decay_at(rate):
    @numba.njit
    def decay(t, y, p, dydt):
        dydt[0] = -rate * y[0]
    return decay


def test_bindings_that_differ_only_in_a_closure_value_compile_to_different_loops():
    """The cache digest reads a bound function's closure: y' = -k y for k = 1 and 2 under one name."""
    ends = []
    for rate in (1.0, 2.0):
        loop = rk.compile_loop("test_closure_decay", rhs=decay_at(rate), events=never, n_events=1)
        y = np.array([1.0])
        status, t, _, _ = loop(0.0, y, 0.0, 1.0, np.zeros(1), 1e-10, np.full(1, 1e-12), 1.0, 0,
                               np.empty((0, 1)), 10**6, np.zeros(rk.N_STATS, np.int64), rk.new_carry("dop853"))
        assert status == rk.FINISHED and t == 1.0
        ends.append(y[0])
    assert ends == pytest.approx([math.exp(-1.0), math.exp(-2.0)], rel=1e-8)


def test_the_loop_template_is_built_through_compile_loop():
    with pytest.raises(TypeError, match="compile_loop"):
        rk.specialize(rk.adaptive_loop, "test_unbound", rhs=oscillator, events=never, n_events=1)
