"""Rolling resistance and the air layer, each acting alone on the commercial toy (rigid), approach
their own late-time asymptotics (``docs/model.md``):

* rolling resistance delta: theta ~ (t0 - t)^2, phi' ~ (t0 - t)^-1, and from a small start
  theta0, t0 = (3 R / 2 delta) sqrt(R / g) sqrt(theta0), as for the paper's constant d2 = delta m g;
* Moffatt's air layer mu: theta ~ (t0 - t)^(1/3), phi' ~ (t0 - t)^(-1/6), and
  t0 = m theta0^3 / (2 pi mu R).

The exponents are the analysis's own local exponents (``rise_fit_theta``, ``rise_fit_phidot``),
within 5 % over a decade of t0 - t the run resolves. The shipped ``toy`` scene, with both laws,
hands over from one regime to the other.
"""
import math
import warnings

import numpy as np
import pytest

from pipeline.analysis.measure import end_of_rolling, rate_rise_fits
from pipeline.audio.renders import AUDIBLE_HZ
from pipeline.scene import load_scene
from pipeline.simulation import sample_rate, simulate

from conftest import real_disk

DELTA = 25e-6     # m
AIR = 1.8e-5      # Pa s, air at 20 C
R, G = 0.0375, 9.81


def _toy(dissipation, theta_deg, theta_min_deg):
    return real_disk("toy", model="rigid", dissipation={"d": [0, 0, 0], "beta": 0, **dissipation},
                     initial={"kind": "pseudosteady", "theta_deg": theta_deg}, t_end=400.0,
                     solver={"theta_min_deg": theta_min_deg, "fs": 2000, "rtol": 1e-10})


def _exponents(fit, lo, hi):
    rows = fit["local_exponent"]
    tau, n = np.array(rows["t0_minus_t_s"]), np.array(rows["n"])
    use = (tau >= lo) & (tau <= hi)
    assert use.sum() >= 3, rows
    return n[use]


@pytest.fixture(scope="module")
def rolling():
    scene = _toy({"rolling_resistance": DELTA}, 10.0, 0.1)
    return scene, simulate(scene)


def _nutation(run, t_s):
    """The precession's relative modulation (std / mean) over 0.2 s about ``t_s``."""
    s = run.signals
    near = np.abs(s["t"] - t_s) <= 0.1
    return float(np.std(s["phidot"][near]) / np.mean(np.abs(s["phidot"][near])))


@pytest.fixture(scope="module")
def air():
    scene = _toy({"air_viscosity": AIR}, 3.0, 0.02)
    return scene, simulate(scene)


def test_rolling_resistance_gives_theta_squared_and_an_inverse_precession(rolling):
    scene, run = rolling
    fits = rate_rise_fits(run.signals)
    theta, precession = fits["rise_fit_theta"], fits["rise_fit_phidot"]
    tau_last = min(theta["local_exponent"]["t0_minus_t_s"])
    assert np.all(np.abs(_exponents(theta, tau_last, 10 * tau_last) / 2.0 - 1.0) < 0.05)
    assert np.all(np.abs(_exponents(precession, tau_last, 10 * tau_last) / 1.0 - 1.0) < 0.05)
    t0 = 1.5 * R / DELTA * math.sqrt(R / G) * math.sqrt(math.radians(10.0))
    assert precession["t0"] == pytest.approx(t0, rel=5e-3)
    assert run.checks["energy_budget_error"] < 1e-9


def test_a_constant_d2_has_the_same_asymptotics_but_lets_the_nutation_grow(rolling):
    """The paper's d2 = delta m g, which rolling resistance equals late in the motion: the same t0 and
    theta ~ (t0 - t)^2; but d2 acts about a2 alone, while rolling resistance's moment along omega_t
    also opposes theta' and damps the nutation, which under d2 grows to modulate phi' by > 10 %."""
    scene = _toy({"d": [0, DELTA * rolling[0].disk.mass * G, 0]}, 10.0, 0.1)
    run = simulate(scene)
    fits = rate_rise_fits(run.signals)
    theta = fits["rise_fit_theta"]
    tau_last = min(theta["local_exponent"]["t0_minus_t_s"])
    assert np.all(np.abs(_exponents(theta, tau_last, 10 * tau_last) / 2.0 - 1.0) < 0.05)
    t0 = 1.5 * R / DELTA * math.sqrt(R / G) * math.sqrt(math.radians(10.0))
    assert fits["rise_fit_phidot"]["t0"] == pytest.approx(t0, rel=5e-3)
    end = run.t_stop - 0.5
    assert _nutation(run, end) > 0.1 > 0.02 > _nutation(rolling[1], end)


def test_the_air_layer_gives_moffatts_one_third_and_one_sixth(air):
    scene, run = air
    fits = rate_rise_fits(run.signals)
    # Within ~0.1 s of t0 the layer damps omega_t within a few turns (its time m theta^3 / (pi mu R)
    # is 2 (t0 - t)) and the rolling gives way: the decade before that is the asymptotic one.
    assert np.all(np.abs(_exponents(fits["rise_fit_theta"], 0.3, 3.0) * 3.0 - 1.0) < 0.05)
    assert np.all(np.abs(_exponents(fits["rise_fit_phidot"], 0.3, 3.0) * 6.0 - 1.0) < 0.05)
    t0 = scene.disk.mass * math.radians(3.0) ** 3 / (2 * math.pi * AIR * R)
    assert fits["rise_fit_phidot"]["t0"] == pytest.approx(t0, rel=1e-2)
    assert run.checks["energy_budget_error"] < 1e-9


def test_the_air_layer_ends_the_rolling_and_the_fits_stop_there(air):
    _, run = air
    s = run.signals
    precession = np.abs(s["phidot"])
    assert precession[-1] < 0.01 * precession.max()   # the disk no longer rolls at the end
    fit = rate_rise_fits(s)["rise_fit_phidot"]
    peak = s["t"][np.argmax(precession)]
    assert peak <= fit["window_s"][1] < peak + 0.005 < s["t"][-1] - 0.01  # cut just past the peak


def test_a_spun_disks_early_spike_does_not_end_its_rolling(scene_factory):
    """The nonsteady start's precession spikes at 0.23 s (12 Hz) and stays below half of that for
    seconds: the rolling runs to the run's end all the same."""
    run = simulate(scene_factory(initial={"kind": "axis_spin", "theta_deg": 20, "omega": -1.5}, t_end=10.0,
                                 dissipation={"d": [15, 1.5, 0], "beta": 100}), fs=1000.0)
    precession = np.abs(run.signals["phidot"])
    assert np.argmax(precession) < 0.05 * precession.size and precession[precession.size // 5] < 0.5 * precession.max()
    assert end_of_rolling(run.signals)["spin_time_s"] == run.signals["t"][-1]


def test_the_shipped_toy_spins_about_100_s_and_ends_in_the_air_layers_regime():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # rigid: no thin-plate warning for the thick toy
        scene = load_scene("toy")
        assert scene.model == "rigid" and sample_rate(scene) == 5000.0  # 20 x 213 Hz at 0.02 deg, rounded up
        run = simulate(scene)
    assert run.stop_reason == "theta_min" and run.checks["energy_budget_error"] < 1e-9
    end = end_of_rolling(run.signals)
    assert 80.0 < end["spin_time_s"] < 120.0             # the ~100 s the rolling resistance is set for
    assert end["peak_precession_hz"] > AUDIBLE_HZ       # its whirr rises into hearing: true pitch
    assert 0.5 * end["peak_precession_hz"] <= end["final_precession_hz"] <= end["peak_precession_hz"]
    theta = rate_rise_fits(run.signals)["rise_fit_theta"]["local_exponent"]
    tau, n = np.array(theta["t0_minus_t_s"]), np.array(theta["n"])
    late, early = n[(tau > 0.01) & (tau < 1.0)], n[tau > 20.0]
    assert late.size >= 6 and abs(np.median(late) * 3.0 - 1.0) < 0.15   # the air layer's 1/3
    assert early.size >= 2 and np.all(early > 0.7)                       # rolling resistance's side


@pytest.mark.parametrize("sign", ["smooth", "exact"])
def test_every_law_together_closes_the_energy_budget_on_the_flexible_paper_disk(scene_factory, sign):
    """The paper's moments, structural damping, rolling resistance and an air layer 50 times air's,
    on the deformable disk: E(t) + W(t) = E(0) to 1e-8, and each law takes its share; under Coulomb
    contact (mu = 0.1: it slides over a third of the run) as well, with either stick."""
    laws = {"d": [30, 3, 0], "beta": 100, "rolling_resistance": 1e-3, "air_viscosity": 1e-3}
    run = simulate(scene_factory(dissipation=laws, friction={"sign": sign}, t_end=4.0))
    assert run.stop_reason == "t_end" and run.checks["energy_budget_error"] < 1e-8
    for stick in ("exact", "smooth"):
        sliding = simulate(scene_factory(dissipation=laws, friction={"sign": sign}, t_end=4.0,
                                         contact={"law": "coulomb", "mu": 0.1, "stick": stick}))
        assert sliding.stop_reason == "t_end" and sliding.checks["energy_budget_error"] < 1e-8, stick
        assert sliding.contact["sliding_fraction"] > 0.3 and sliding.contact["sliding_work_J"] > 0.0
    paper = simulate(scene_factory(dissipation={"d": [30, 3, 0], "beta": 100}, friction={"sign": sign}, t_end=4.0))
    assert run.signals["dissipated"][-1] > 1.01 * paper.signals["dissipated"][-1]
