"""Coulomb contact: P slides once the reaction leaves the friction cone.

* A vertical disk launched sliding in its plane without spin (the textbook case): the friction
  -mu m g decelerates the centre and spins the disk up, v = v0 - mu g t and R |psi'| = 2 mu g t,
  until it rolls at t* = v0 / (3 mu g) with v = 2 v0 / 3, having dissipated m v0^2 / 6.
* A contact with friction to spare reproduces the rolling law (the slip stays within its width).
* The scene schema refuses what the law cannot mean.
"""
import dataclasses
import math

import numpy as np
import pytest

from pipeline.integrate import driver
from pipeline.integrate.steppers import CompiledStepper
from pipeline.physics import parameters as P
from pipeline.analysis.contact import contact_diagnostics
from pipeline.scene import SceneError, project_scene, scene_from_dict
from pipeline.simulation import disk_loop, disk_problem, simulate, trajectory

from conftest import real_disk

MU, V0 = 0.3, 0.5   # -, m/s
R, G = 0.0375, 9.81


def _toy_coulomb(**changes):
    return real_disk("toy", model="rigid", dissipation={"d": [0, 0, 0], "beta": 0}, **changes)


@pytest.fixture(scope="module", params=["exact", "smooth", "kinetic"])
def launched(request):
    """The toy standing vertical (theta = pi / 2 exactly: no gravity torque), sliding at V0 along a1;
    ``kinetic``: the exact stick with a static mu of 2 MU (sliding at MU, the same motion)."""
    contact = ({"law": "coulomb", "mu": 2 * MU, "mu_kinetic": MU} if request.param == "kinetic"
               else {"law": "coulomb", "mu": MU, "stick": request.param})
    scene = _toy_coulomb(t_end=0.1, solver={"fs": 20000, "rtol": 1e-10}, contact=contact)
    problem = disk_problem(scene)
    y0 = np.zeros(P.N_SLIDING_STATE)
    y0[P.THETA] = 0.5 * math.pi
    y0[P.SLIP_X] = V0  # phi = 0: a1 = e_x
    problem = dataclasses.replace(problem, y0=y0)
    sol = driver.run(problem, CompiledStepper(disk_loop(scene), method="auto", max_steps=10 ** 7))
    return scene, trajectory(problem, sol)


def test_sliding_disk_rolls_at_two_thirds(launched):
    scene, run = launched
    s = run.signals
    t_star = V0 / (3 * MU * G)
    sliding = s["t"] < 0.95 * t_star
    rolling = s["t"] > 1.05 * t_star
    assert sliding.sum() > 100 and rolling.sum() > 100
    speed = s["x1dot"]
    assert np.allclose(speed[sliding], V0 - MU * G * s["t"][sliding], rtol=0, atol=1e-8)
    assert np.allclose(-R * s["psidot"][sliding], 2 * MU * G * s["t"][sliding], rtol=0, atol=1e-8)
    assert np.allclose(s["slip_x"][sliding], V0 - 3 * MU * G * s["t"][sliding], rtol=0, atol=1e-8)
    # then rolls: the slip within a few widths (exactly 0 once the exact stick holds it), the speed 2/3 of the launch
    width = scene.contact.width
    assert np.max(np.abs(s["slip_x"][rolling])) < (0.0 if scene.contact.stick == "exact" else 3 * width) + 1e-300
    assert abs(speed[rolling][-1] - 2 * V0 / 3) < 10 * width
    assert abs(s["thetadot"]).max() < 1e-9 and abs(s["slip_y"]).max() < 1e-9
    # the friction force sat on the cone while sliding, and the work is m v0^2 / 6
    assert np.allclose(s["Fx"][sliding], -MU * s["Fz"][sliding], rtol=1e-9)
    m = scene.disk.mass
    # (the exact stick sets the caught slip, at most a width, to 0: m V0 width of kinetic energy at most)
    assert abs(s["dissipated"][-1] - m * V0 ** 2 / 6) < 1e-6 * m * V0 ** 2 + m * V0 * width
    assert run.checks["energy_budget_error"] < 1e-9
    assert run.checks["rolling_residual"] < 1e-12


#: The shipped toy's dissipation (rolling resistance and air; no d1, whose knee moves Fz with theta').
TOY_DISSIPATION = {"d": [0, 0, 0], "beta": 0, "rolling_resistance": 1.8e-5, "air_viscosity": 1.8e-5}


@pytest.fixture(scope="module")
def toy_runs():
    """The toy from 20 deg for 5 s, rolling, and under Coulomb contact with friction to spare at slip
    widths of 1e-5 and 1e-6 m/s."""
    base = dict(model="rigid", t_end=5.0, solver={"fs": 2000, "rtol": 1e-10}, dissipation=TOY_DISSIPATION)
    return simulate(real_disk("toy", **base)), [
        simulate(real_disk("toy", contact={"law": "coulomb", "mu": 2.0, "width": width, "stick": stick}, **base))
        for width, stick in ((1e-5, "smooth"), (1e-6, "smooth"), (1e-6, "exact"))]


def test_stuck_contact_converges_to_the_rolling_law(toy_runs):
    """Stuck, the regularised contact (stick: smooth) creeps at a slip of ~width x |F_t| / (mu Fz): its
    distance from the rolling law falls with the width, 10x per decade (measured 1.6e-5 and 1.6e-6
    in theta)."""
    rolling, (*coulomb, _) = toy_runs
    a = rolling.signals
    distance = []
    for run, width in zip(coulomb, (1e-5, 1e-6)):
        b = run.signals
        assert a["t"].size == b["t"].size and run.stop_reason == rolling.stop_reason
        assert np.hypot(b["slip_x"], b["slip_y"]).max() < 0.1 * width  # deep in the knee: stuck throughout
        distance.append({name: np.max(np.abs(a[name] - b[name])) / np.max(np.abs(a[name]))
                         for name in ("theta", "phidot", "Fz", "Fx")})
        assert run.checks["energy_budget_error"] < 1e-8
        assert run.checks["rolling_residual"] < 1e-10
    assert distance[1]["theta"] < 3e-6 and distance[1]["phidot"] < 6e-6 and distance[1]["Fz"] < 1e-6
    for name in ("theta", "phidot", "Fz", "Fx"):
        assert 5.0 < distance[0][name] / distance[1][name] < 20.0, (name, distance)


def test_exact_stick_is_the_rolling_law_at_its_cost(toy_runs):
    """The exact stick holds P by the rolling constraint: the same equations as the rolling law, so
    the same motion to the tolerance (rtol 1e-10: the slip's two states, at 0, join the error norm and
    the steps differ), at the rolling law's cost (the smooth stick's stiff knee takes 20x its
    evaluations)."""
    rolling, (_, smooth, exact) = toy_runs
    a, b = rolling.signals, exact.signals
    for name in ("theta", "phidot", "Fz", "Fx"):
        assert np.max(np.abs(a[name] - b[name])) <= 1e-8 * np.max(np.abs(a[name])), name
    assert not b["slip_x"].any() and not b["slip_y"].any()
    assert exact.stats["rhs_evaluations"] <= 1.1 * rolling.stats["rhs_evaluations"]
    assert smooth.stats["rhs_evaluations"] > 5 * exact.stats["rhs_evaluations"]
    assert exact.contact["sliding_s"] == 0.0 and exact.contact["first_slide_s"] is None


@pytest.fixture(scope="module")
def coin_runs():
    """The shipped coin (mu = 0.3) for 3 s, rolling and under Coulomb contact with each stick, and with
    the exact stick sliding at mu_kinetic = 0.25."""
    base = dict(t_end=3.0, solver={"fs": 5000, "theta_min_deg": 0.02})
    coin = {k: v for k, v in project_scene("coin").items() if k not in ("contact", "t_end", "solver")}

    def run(contact):
        return simulate(scene_from_dict({**coin, **base, "contact": contact}, name="coin"))
    return (run({"law": "rolling"}), run({"law": "coulomb", "mu": 0.3, "stick": "exact"}),
            run({"law": "coulomb", "mu": 0.3, "stick": "smooth"}),
            run({"law": "coulomb", "mu": 0.3, "mu_kinetic": 0.25}))


def test_sliding_starts_where_rolling_leaves_the_cone(coin_runs):
    """The exact stick slides when the rolling law's reaction reaches mu Fz: at the sample the rolling
    run's contact diagnostics name (2.1828 s, 18.6 deg on the coin); the smooth stick within 10 ms
    (its creeping slip grips at 0.995 of the cone). Both then slide to the end of the run with the
    friction on the cone, and their mean motions agree (theta and phi' over the last 0.5 s)."""
    rolling, exact, smooth, _ = coin_runs
    s = rolling.signals
    onset = contact_diagnostics(s["t"], s["Fx"], s["Fy"], s["Fz"], mu=(0.3,))["slip_onset_s"]["0.3"]
    assert abs(exact.contact["first_slide_s"] - onset) <= 1.5 / 5000
    assert abs(smooth.contact["first_slide_s"] - onset) < 0.01
    assert exact.stats["friction_segments"]["contact_slide"] == 1
    for run in (exact, smooth):
        b = run.signals
        late = b["t"] > onset + 0.05
        ratio = np.hypot(b["Fx"], b["Fy"])[late] / b["Fz"][late]
        assert np.all(ratio <= 0.3 * (1 + 1e-9)) and np.median(ratio) > 0.299
        assert run.checks["energy_budget_error"] < 1e-8
    last = exact.signals["t"] > 2.5  # the nutation's phase drifts with the onset: compare its means
    for name in ("theta", "phidot"):
        a, b = np.mean(exact.signals[name][last]), np.mean(smooth.signals[name][last])
        assert abs(a - b) < 2e-4 * abs(a), (name, a, b)


def test_a_kinetic_coefficient_grips_at_mu_and_slides_below(coin_runs):
    """mu_kinetic = 0.25 < mu = 0.3: the coin grips as long as with mu alone (the cone is mu's), then
    slides with |F_t| = 0.25 Fz, and the stuck contact never came near its cone again: it does not
    re-stick, since rolling needs more than 0.3 from the onset on."""
    _, exact, _, kinetic = coin_runs
    assert kinetic.contact["first_slide_s"] == exact.contact["first_slide_s"]
    assert kinetic.contact["mu_kinetic"] == 0.25 and kinetic.contact["mu"] == 0.3
    b = kinetic.signals
    onset = kinetic.contact["first_slide_s"]
    ratio = np.hypot(b["Fx"], b["Fy"]) / b["Fz"]
    assert np.all(ratio[b["t"] < onset - 1e-3] <= 0.3)
    late = ratio[b["t"] > onset + 0.05]
    assert np.all(late <= 0.25 * (1 + 1e-9)) and np.median(late) > 0.249
    assert kinetic.stats["friction_segments"]["contact_slide"] == 1
    assert kinetic.checks["energy_budget_error"] < 1e-8


@pytest.mark.parametrize("contact, field, words", [
    ({"law": "coulomb"}, "contact.mu", "is missing"),
    ({"law": "coulomb", "mu": 0}, "contact.mu", "in (0, 10]"),
    ({"law": "coulomb", "mu": 0.3, "width": 0}, "contact.width", "in [1e-12, 1]"),
    ({"law": "slippery"}, "contact.law", "rolling"),
    ({"law": "rolling", "mu": 0.3}, "contact.mu", "never slides"),
    ({"law": "coulomb", "mu": 0.3, "stick": "sticky"}, "contact.stick", "exact or smooth"),
    ({"law": "coulomb", "mu": 0.3, "mu_kinetic": 0.4}, "contact.mu_kinetic", "above mu"),
    ({"law": "coulomb", "mu": 0.3, "mu_kinetic": 0.2, "stick": "smooth"}, "contact.mu_kinetic", "stick: exact"),
    ({"law": "rolling", "mu_kinetic": 0.2}, "contact.mu_kinetic", "never slides"),
])
def test_bad_contact_names_the_field(contact, field, words):
    with pytest.raises(SceneError) as err:
        _scene(contact=contact)
    message = str(err.value)
    assert field in message and words in message, message


def test_slip_needs_the_coulomb_law():
    with pytest.raises(SceneError, match=r"initial\.slip.*contact\.law: coulomb"):
        _scene(initial={"kind": "pseudosteady", "theta_deg": 20, "slip": [0.1, 0.0]})
    assert _scene(initial={"kind": "pseudosteady", "theta_deg": 20, "slip": [0.1, 0.0]},
                  contact={"law": "coulomb", "mu": 0.3}).initial.slip == (0.1, 0.0)


def _scene(**changes):
    from conftest import REAL_DISKS
    data = {**REAL_DISKS["toy"], "model": "rigid", "initial": {"kind": "pseudosteady", "theta_deg": 20},
            "t_end": 1.0, **changes}
    return scene_from_dict(data, name="toy")
