import numpy as np
import pytest

from pipeline.analysis.contact import contact_diagnostics, friction_ratio
from pipeline.analysis.rise import fit_rise


def test_slip_onset_and_liftoff_from_known_forces():
    t = np.linspace(0.0, 10.0, 1001)
    fz = 600.0 - 65.0 * t           # reaches 0 at t = 9.2307...
    ft = 10.0 + 20.0 * t            # friction grows
    fx, fy = ft * np.cos(t), ft * np.sin(t)
    out = contact_diagnostics(t, fx, fy, fz, mu=(0.2, 0.5))
    # ft > mu fz  <=>  t > (mu 600 - 10) / (20 + 65 mu)
    for mu in (0.2, 0.5):
        expected = (mu * 600 - 10) / (20 + 65 * mu)
        assert out["slip_onset_s"][f"{mu:g}"] == pytest.approx(expected, abs=0.011)
    assert out["liftoff_s"] == pytest.approx(600 / 65, abs=0.011)
    assert out["min_normal_N"] == pytest.approx(fz[-1]) and out["min_normal_t"] == 10.0
    ratio = friction_ratio(fx, fy, fz)
    assert np.all(np.isnan(ratio[fz <= 0])) and ratio[0] == pytest.approx(10 / 600)


def test_no_slip_and_no_liftoff():
    t = np.linspace(0, 1, 11)
    out = contact_diagnostics(t, np.ones(11), np.zeros(11), 100 + t, mu=(0.3,))
    assert out["slip_onset_s"] == {"0.3": None} and out["liftoff_s"] is None
    assert out["min_normal_N"] == 100.0 and out["min_normal_t"] == 0.0


@pytest.mark.parametrize("n", [1 / 6, 0.5, 1.0])
def test_rise_fit_recovers_exponent_and_singular_time(n):
    rng = np.random.default_rng(1)
    t = np.linspace(0.0, 14.0, 300)
    f = 3.0 * (15.0 - t) ** (-n)
    err = 0.002 * f
    noisy = f * (1 + 0.002 * rng.standard_normal(t.size))
    out = fit_rise(t, noisy, hz_err=err)
    assert out["n"] == pytest.approx(n, abs=max(4 * out["n_err"], 1e-3))
    assert out["t0"] == pytest.approx(15.0, abs=max(4 * out["t0_err"], 1e-3))
    assert 0 < out["n_err"] < 0.1 and out["window_s"][1] == pytest.approx(14.0)


def test_rise_fit_refuses_a_falling_track():
    t = np.linspace(0, 10, 50)
    assert fit_rise(t, 10 - 0.5 * t)["n"] is None
    assert fit_rise(t[:3], t[:3] + 1)["n"] is None


def test_rise_fit_says_how_far_t0_lies_past_the_data_and_spans_agree_on_a_pure_law():
    t = np.linspace(0.0, 14.0, 600)
    f = 3.0 * (15.0 - t) ** -1.0
    out = fit_rise(t, f, hz_err=1e-4 * f)
    assert out["t0_beyond_data_s"] == pytest.approx(1.0, abs=1e-3)
    spread = out["window_spread"]
    assert spread["spans_s"] == [2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0]
    assert np.allclose(spread["n"], 1.0, atol=1e-3) and np.allclose(spread["t0"], 15.0, atol=1e-3)


def test_rise_fit_error_includes_the_spread_over_spans():
    # The local exponent drifts from 0.5 to 1 along the track: no single power law fits, and the
    # span chosen moves n far beyond the covariance's 1-sigma.
    t = np.linspace(0.0, 14.0, 600)
    tau = 15.0 - t
    f = 3.0 * tau ** -(0.5 + 0.5 * t / 14.0)
    out = fit_rise(t, f, hz_err=1e-3 * f)
    lo, hi = out["window_spread"]["n_range"]
    assert hi - lo > 0.1
    assert out["n_err"] >= 0.5 * (hi - lo) > 10 * out["n_fit_err"]
    lo, hi = out["window_spread"]["t0_range"]
    assert out["t0_err"] >= 0.5 * (hi - lo) > 0
