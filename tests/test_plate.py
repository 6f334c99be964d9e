"""The plate model (``model: plate``): its equations against an independent derivation, the
paper's shape against the flexible model, the free-plate frequencies, the energy budget."""
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plate_derivation as PD  # noqa: E402

from pipeline import physics, simulation  # noqa: E402
from pipeline.physics import dynamics, parameters as P, plate  # noqa: E402
from pipeline.physics.modes import plate_members  # noqa: E402
from pipeline.scene import SceneError, paper_scene, scene_from_dict  # noqa: E402

#: The free circular plate's lam^2 by (n, s), nu = 0.3, as tabulated from exact solutions (Amabili,
#: Pasqualini & Dalpiaz, J. Sound Vib. 188 (1995) 685, Table 1; Itao & Crandall, J. Appl. Mech. 46
#: (1979) 448). Leissa's Table 2.3 (nu = 0.33, Colwell & Hardy) lies up to 0.17 % off them for the
#: lowest three modes, so it cannot test to 0.1 % (tests/test_audio.py holds it to 0.5 %).
LEISSA = {(2, 0): 5.358, (0, 1): 9.003, (3, 0): 12.439, (1, 1): 20.475, (4, 0): 21.835, (0, 2): 38.443}


def plate_scene(modes=((0, 1), (2, 0)), shape="free", **changes):
    plate_block = {"modes": [list(m) for m in modes], "shape": shape, **changes.pop("plate", {})}
    return scene_from_dict(paper_scene(model="plate", plate=plate_block, **changes), name="plate")


def random_state(rng, n_members, *, deflection):
    y = np.zeros(P.N_STATE + 2 * (n_members - 1))
    y[P.PHI], y[P.THETA], y[P.PSI] = rng.uniform(-3, 3), rng.uniform(0.1, 1.0), rng.uniform(-3, 3)
    y[P.PHIDOT], y[P.THETADOT], y[P.PSIDOT] = rng.choice([-1, 1], 3) * rng.uniform(0.5, 10, 3)
    for k in range(n_members):
        iq, idq = plate.member_slots(k)
        y[iq], y[idq] = rng.normal() * deflection, rng.normal() * 100 * deflection
    return y


@pytest.mark.parametrize("modes", [((0, 1),), ((0, 1), (2, 0)), ((2, 0), (0, 1), (3, 0), (1, 1))])
def test_kernel_agrees_with_an_independent_derivation_at_random_states(modes):
    """The compiled right-hand side against tests/plate_derivation.py (Lagrange with multipliers,
    from the energies) at 12 random states, with the paper's moments (smooth law) and damping."""
    rng = np.random.default_rng(len(modes))
    scene = plate_scene(modes, friction={"sign": "smooth", "width": 0.5})
    p = physics.parameter_vector(scene)
    p[P.KNEE] = 0.0  # the physical theta' in its slot
    members = plate_members(scene.disk, scene.plate.modes, "free")
    worst = 0.0
    for _ in range(12):
        y = random_state(rng, len(members), deflection=1e-4)
        udot, _, force, _, _, modal, _ = plate.plate_dynamics(y, p)
        st, ct = np.sin(y[P.THETA]), np.cos(y[P.THETA])
        om = (y[P.THETADOT], -y[P.PSIDOT] * st, y[P.PHIDOT] + y[P.PSIDOT] * ct)
        s1, s2, s3, _ = dynamics.dissipative_moment(*om, st, p, False)
        a1, a2 = np.array([np.cos(y[P.PHI]), np.sin(y[P.PHI]), 0.0]), np.array([-np.sin(y[P.PHI]), np.cos(y[P.PHI]), 0.0])
        couple = -(s1 * a1 + s2 * a2 + s3 * np.array([0.0, 0.0, 1.0]))
        slots = [plate.member_slots(k) for k in range(len(members))]
        ref = PD.accelerations(y[[P.PHI, P.THETA, P.PSI]], (y[P.PHIDOT], y[P.THETADOT], y[P.PSIDOT]),
                               [y[i] for i, _ in slots], [y[j] for _, j in slots], m=scene.disk.mass, R=scene.disk.R,
                               g=scene.g, beta=scene.dissipation.beta, M=couple,
                               members=[(m.n, m.trig, m.rim, m.first_moment, m.mass, m.stiffness) for m in members])
        modal_acc = [plate.modal_acceleration(y, p, k, modal) for k in range(len(members))]
        for ours, theirs in ((udot, ref["angular"]), (force, ref["force"]), (modal_acc, ref["modal"])):
            worst = max(worst, np.max(np.abs(np.subtract(ours, theirs))) / np.max(np.abs(theirs)))
    assert worst < 1e-9


def test_paper_shape_is_the_flexible_model_along_the_papers_scene():
    """shape paper, modes [[0, 1]]: the same rates as model flexible at the paper scene's states
    (to round-off), and the same run to the tolerance's level."""
    flexible = scene_from_dict(paper_scene(t_end=2.0), name="flexible")
    paper = plate_scene(((0, 1),), "paper", t_end=2.0)
    run = simulation.simulate(flexible)
    p_flex, p_plate = physics.parameter_vector(flexible), physics.parameter_vector(paper)
    p_flex[P.KNEE] = p_plate[P.KNEE] = 0.0
    names = ("x1", "y1", "phi", "theta", "psi", "w1", "phidot", "thetadot", "psidot", "w1dot", "dissipated")
    states = np.stack([run.signals[n] for n in names], axis=1)[::50]
    rates = np.zeros((2, *states.shape))
    for i, y in enumerate(states):
        dynamics.rhs(0.0, y, p_flex, rates[0, i])
        plate.plate_rhs(0.0, y, p_plate, rates[1, i])
    scale = np.max(np.abs(rates[0]), axis=0)   # each rate's size along the run
    assert np.max(np.abs(rates[1] - rates[0]) / scale) < 1e-10
    other = simulation.simulate(paper)
    for name in ("theta", "phidot", "w1", "Fz"):
        assert np.max(np.abs(other.signals[name] - run.signals[name])) < 1e-6 * np.max(np.abs(run.signals[name]))
    assert np.max(np.abs(other.signals["energy"] - run.signals["energy"])) < 1e-9 * run.signals["energy"][0]


def test_free_members_ring_at_leissas_free_plate_frequencies():
    """Each member floating free (no contact, no gravity: c q'' + K q = 0) rings at
    lam^2 / R^2 sqrt(D / (rho c)) / 2 pi, lam^2 from Leissa's table, within 0.1 %; the
    stiffness is Kirchhoff's strain energy of the shape, not the eigenvalue."""
    scene = plate_scene(tuple(LEISSA))
    disk = scene.disk
    scale = np.sqrt(disk.E * disk.c ** 3 / (12 * (1 - disk.nu ** 2)) / (disk.rho * disk.c)) / (2 * np.pi * disk.R ** 2)
    members = plate_members(disk, scene.plate.modes, "free")
    assert len(members) == 2 + 1 + 2 + 2 + 2 + 1
    for member in members:
        assert member.frequency_hz == pytest.approx(LEISSA[member.n, member.s] * scale, rel=1e-3)
        assert abs(member.first_moment) < 1e-12 * member.mass   # orthogonal to the rigid translation
        assert member.rim == 1.0


def test_paper_shape_has_the_papers_integrals():
    scene = plate_scene(((0, 1),), "paper")
    (member,) = plate_members(scene.disk, ((0, 1),), "paper")
    m = scene.disk.mass
    assert (member.first_moment, member.mass, member.stiffness) == pytest.approx((m / 2, m / 3, scene.disk.stiffness),
                                                                                  rel=1e-12)


def test_three_modes_conserve_energy_and_close_the_budget():
    """No dissipation: E conserved to 1e-9 over 10 s with (0,1), (2,0), (3,0) (five members);
    with the paper's dissipation E + W stays E(0) to 1e-9."""
    modes = ((0, 1), (2, 0), (3, 0))
    conservative = plate_scene(modes, t_end=10.0, dissipation={"d": [0, 0, 0], "beta": 0})
    run = simulation.simulate(conservative)
    assert run.stop_reason == "t_end"
    assert run.checks["energy_budget_error"] < 1e-9
    assert max(run.checks["holonomic_residual"], run.checks["rolling_residual"]) < 1e-12
    assert np.max(np.abs(run.signals["q30c"])) > 1e-6   # the members move
    damped = simulation.simulate(plate_scene(modes, t_end=3.0))
    assert damped.checks["energy_budget_error"] < 1e-9
    assert damped.signals["dissipated"][-1] > 1.0


def test_rim_modes_are_driven_by_the_rolling_contact():
    """The (2,0) members, at rest at the start, are driven by the contact sweeping the rim, and
    the rim's deflection at the contact moves the centre's height off R sin(theta)."""
    run = simulation.simulate(plate_scene(t_end=1.0))
    rim = np.hypot(run.signals["q20c"], run.signals["q20s"])
    assert rim[0] == 0.0 and rim[-200:].min() > 1e-4
    assert np.max(np.abs(run.signals["z1"] - 0.5 * np.sin(run.signals["theta"]))) > 1e-5


@pytest.mark.parametrize("plate_block, contact, fix", [
    ({"modes": [[1, 0]]}, None, "plate.modes[0]"),
    ({"modes": [[2, 0]], "shape": "paper"}, None, "plate.modes[0]"),
    ({"modes": [[0, 1], [0, 1]]}, None, "plate.modes"),
    ({"modes": []}, None, "plate.modes"),
    ({"modes": [[0, 1]]}, {"law": "coulomb", "mu": 0.3}, "contact.law"),
])
def test_bad_plate_blocks_are_refused_naming_the_field(plate_block, contact, fix):
    data = paper_scene(model="plate", plate=plate_block)
    if contact:
        data["contact"] = contact
    with pytest.raises(SceneError, match=fix.replace("[", r"\[").replace("]", r"\]")):
        scene_from_dict(data, name="bad")


def test_exact_law_stick_holds_theta_with_the_moment_it_reports():
    """Under the exact law with theta' sticking, theta'' = 0 and the holding ratio is the d1 moment
    (over d1) that, applied as a slipping term, gives theta'' = 0 with the same accelerations; with
    the paper's shape it is the flexible model's."""
    rng = np.random.default_rng(7)
    exact = {"sign": "exact", "width": 1e-7}
    free = physics.parameter_vector(plate_scene(friction=exact))
    paper = physics.parameter_vector(plate_scene(((0, 1),), "paper", friction=exact))
    flexible = physics.parameter_vector(scene_from_dict(paper_scene(friction=exact), name="flexible"))
    for _ in range(6):
        y = random_state(rng, 3, deflection=1e-4)
        y[P.THETADOT] = 0.0
        p = free.copy()
        p[P.STICK1] = 1.0
        udot, _, _, _, hold, _, _ = plate.plate_dynamics(y, p)
        assert udot[1] == 0.0 and hold != 0.0
        slipping = p.copy()
        slipping[P.STICK1], slipping[P.D1], slipping[P.SLIP1] = 0.0, abs(hold) * p[P.D1], np.sign(hold)
        again, _, _, _, _, _, _ = plate.plate_dynamics(y, slipping)
        assert abs(again[1]) < 1e-9 * max(abs(again[0]), abs(again[2]))
        assert np.allclose(again, udot, rtol=1e-9, atol=1e-9 * np.max(np.abs(udot)))
        p_paper, p_flexible = paper.copy(), flexible.copy()
        p_paper[P.STICK1] = p_flexible[P.STICK1] = 1.0
        one_mode = y[:P.N_STATE]
        assert plate.plate_holding_ratio(one_mode, p_paper) == pytest.approx(
            dynamics.holding_ratio(one_mode, p_flexible), rel=1e-10)


def test_exact_law_plate_run_is_cheap_and_closes_its_budget():
    """The shipped plate scene's law: the exact one, segment by segment, with no implicit steps to
    speak of (the smooth law's knee puts Rodas5P on the members' forced response)."""
    run = simulation.simulate(plate_scene(t_end=4.0, friction={"sign": "exact", "width": 1e-7}))
    assert run.stop_reason == "t_end" and run.stats["friction_segments"]["stick"] > 5
    assert run.stats["implicit_steps"] < 0.01 * run.stats["steps"]
    assert run.checks["energy_budget_error"] < 1e-9


def test_a_rim_deflection_that_competes_with_the_tilt_ends_the_run_by_name():
    """A soft plate (E = 20 GPa) bends its rim as much as the tilt lifts it near 6 deg: the run stops
    as rim_contact, its samples kept and its budget closed."""
    scene = plate_scene(t_end=10.0, disk={"E": 20e9, "rho": 7860, "nu": 0.3, "R": 0.5, "c": 0.01},
                        friction={"sign": "exact", "width": 1e-7}, solver={"theta_min_deg": 0.05})
    run = simulation.simulate(scene)
    assert run.stop_reason == "rim_contact"
    assert 3.0 < run.t_stop < 10.0 and np.degrees(run.signals["theta"][-1]) > 1.0
    assert run.signals["t"][-1] <= run.t_stop and run.checks["energy_budget_error"] < 1e-9


def test_a_loss_factor_damps_each_member_at_its_own_frequency():
    """plate.loss_factor eta: member k's damping is eta sqrt(K_k c_k), so that its free ring decays at
    eta omega_k / 2 whatever its mass; the budget closes with it."""
    scene = plate_scene(t_end=2.0, plate={"loss_factor": 0.05},
                        friction={"sign": "exact", "width": 1e-7})
    p = physics.parameter_vector(scene)
    fields = p[P.N_PARAMS:].reshape(-1, P.MEMBER_FIELDS)
    for member, row in zip(plate_members(scene.disk, scene.plate.modes, "free"), fields):
        rate = row[P.MODAL_DAMPING] / (2 * row[P.MODAL_MASS])          # beta / 2c, 1/s
        assert rate == pytest.approx(0.05 * 2 * np.pi * member.frequency_hz / 2, rel=1e-12)
    run = simulation.simulate(scene)
    assert run.checks["energy_budget_error"] < 1e-9
