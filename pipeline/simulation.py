"""Simulate a scene: compose the integration driver with the disk's equations.

:func:`simulate` is the Python API of the simulate stage; it reads nothing from and
writes nothing to disk. :func:`disk_problem` is the scene as an integration problem, which
the benchmark hands to other steppers.
"""
import functools
import math
from dataclasses import dataclass, field

import numpy as np

from . import physics
from .integrate import driver, rk
from .integrate.steppers import CompiledStepper
from .model_choice import choose_model, frequencies_at_stop, with_model
from .physics import parameters as P
from .physics import plate, switching
from .physics.dynamics import contact_switch, friction_switch
from .physics.friction import EXACT
from .physics.kinematics import rotation_matrix
from .schema.errors import SceneError
from .physics.modes import member_names, plate_members
from .schema.signals import signals_of

#: What the generic loop is bound to for the disk (:func:`pipeline.integrate.rk.compile_loop`).
DISK_BINDINGS = dict(rhs=physics.rhs, events=physics.events, n_events=len(physics.EVENT_NAMES),
                     jacobian_columns=physics.JACOBIAN_COLUMNS, difference_limit=physics.difference_limit,
                     switch_zone=physics.knee_zone)
integrate_disk = rk.compile_loop("deformable_disk", **DISK_BINDINGS)
#: The loop of Coulomb contact's longer state (the slip's columns join the Jacobian), compiled on first use.
integrate_sliding_disk = rk.compile_loop("sliding_disk", **{**DISK_BINDINGS,
                                                            "jacobian_columns": physics.SLIDING_JACOBIAN_COLUMNS})


#: The plate model's loop (:mod:`pipeline.physics.plate`): its length depends on the members, so every
#: column of the Jacobian is differenced.
integrate_plate = rk.compile_loop("plate_disk", rhs=plate.plate_rhs, events=plate.plate_events,
                                  n_events=len(plate.PLATE_EVENT_NAMES), difference_limit=physics.difference_limit,
                                  switch_zone=physics.knee_zone)


def disk_loop(scene):
    """The compiled loop that integrates ``scene``'s state: :data:`integrate_disk`, under Coulomb
    contact :data:`integrate_sliding_disk`, for the plate model :data:`integrate_plate`."""
    if scene.model == "plate":
        return integrate_plate
    return integrate_sliding_disk if scene.contact.law == "coulomb" else integrate_disk


def watched_events(p, *, first_switch=physics.STOP_EVENTS):
    """The disk's events for a stepper that evaluates them one by one: theta_min, and the
    friction switches of the terms that can switch (the exact law, d_i > 0), from event
    ``first_switch`` on (the plate model's come after its three stops); lift-off is watched by the
    compiled loop only."""
    theta_min = float(p[P.THETA_MIN])
    out = [(0, lambda y, p: y[P.THETA] - theta_min)]
    if p[P.SIGN_LAW] == EXACT:
        for term in range(3):
            if p[P.D1 + term] > 0.0:
                out.append((first_switch + term, lambda y, p, term=term: friction_switch(
                    y, p, term, switching.holding_ratio(y, p) if term == 0 and p[P.STICK1] == 1.0 else 0.0)))
    if p[P.CONTACT] == P.COULOMB and p[P.EXACT_STICK] == 1.0:
        for i in range(3):
            out.append((physics.STOP_EVENTS + switching.FRICTION_TERMS + i, lambda y, p, i=i: contact_switch(
                y, physics.knee_rate(y[P.THETADOT], p), p, i)))
    return out


#: The disk as the integration driver sees it: its events and the exact friction law's segments.
DISK = driver.System(rhs=physics.rhs, events=physics.events, event_names=physics.EVENT_NAMES,
                     n_stop_events=physics.STOP_EVENTS,
                     segment_kinds=("stick", "slip", "flip", "contact_slide", "contact_stick", "contact_pass",
                                    "contact_rearm"),
                     start=switching.start, switch=switching.switch, watched_events=watched_events)
#: The plate model as the driver sees it: three stops and the exact friction law's segments (rolling contact).
PLATE = driver.System(rhs=plate.plate_rhs, events=plate.plate_events, event_names=plate.PLATE_EVENT_NAMES,
                      n_stop_events=plate.PLATE_STOP_EVENTS, segment_kinds=("stick", "slip", "flip"),
                      start=switching.start, switch=switching.switch,
                      watched_events=functools.partial(watched_events, first_switch=plate.PLATE_STOP_EVENTS))


def stored_signals(scene):
    """The signal names ``trajectory.npz`` holds for ``scene``: those ``solver.store`` names and
    ``t``, or (``store: null``) every signal of its contact law
    (:func:`pipeline.schema.signals.signals_of`), in that order."""
    every = signals_of(scene.contact.law, scene.plate.modes if scene.model == "plate" else None)
    if scene.solver.store is None:
        return every
    return tuple(name for name in every if name == "t" or name in scene.solver.store)


@dataclass
class Trajectory:
    """Sampled motion of a scene.

    Attributes
    ----------
    signals : dict of str to ndarray, shape (n_samples,)
        ``t`` (s), ``x1, y1, z1`` (m), ``phi, theta, psi`` (rad), ``w1`` (m), their rates
        ``phidot, thetadot, psidot`` (rad/s) and ``w1dot`` (m/s), the reaction force on
        the disk at P ``Fx, Fy, Fz`` (N), ``energy`` = T + V_g + V_e (J) and
        ``dissipated``, the work done so far by friction and damping (J), ``slip_x, slip_y``, the
        velocity of the material point at P (m/s; 0 under the rolling law). For the
        ``quasistatic`` and ``rigid`` models w1 is an output (its static equilibrium, or 0),
        ``w1dot`` its finite-difference rate, and ``energy`` the rigid disk's. For the ``plate``
        model w1 is its first member's coordinate, the others follow by name
        (:func:`pipeline.physics.modes.member_name`, m, and ``...dot``, m/s), and z1 the centre's
        height over the deformed rim's lowest point.
    fs : float
        Sample rate, Hz; sample k is at t = k / fs.
    stop_reason : str
        ``t_end``, ``theta_min``, ``liftoff``, ``step_size_collapse``, ``nonfinite_state``,
        ``max_steps``, ``friction_chatter``, ``rim_contact`` (the plate model:
        :mod:`pipeline.physics.plate`) or ``constraint_residual`` (a sample beyond
        :data:`CONSTRAINT_BOUND`).
    t_stop : float
        Time at which the integration ended, s.
    final_state : ndarray, shape (11,) or (13,) (Coulomb contact: the slip too)
        Physical state at ``t_stop``.
    stats : dict
        Steps, rejected steps, RHS evaluations, compile and run wall times, tolerances.
    checks : dict
        Largest constraint residual and energy-budget error along the samples.
    model : dict
        The model the run used and why (:func:`pipeline.model_choice.choose_model`).
    contact : dict
        The contact law, and under Coulomb contact where it slid (:func:`contact_record`).
    """

    signals: dict
    fs: float
    stop_reason: str
    t_stop: float
    final_state: np.ndarray
    stats: dict = field(default_factory=dict)
    checks: dict = field(default_factory=dict)
    model: dict = field(default_factory=dict)
    contact: dict = field(default_factory=dict)


def initial_state(scene):
    """Integrator state at t = 0 for the scene's ``initial`` block."""
    ini, radius = scene.initial, scene.disk.R
    if ini.kind == "state":
        y = physics.from_coordinates(ini.q, ini.qdot)
    else:
        angles = dict(theta=math.radians(ini.theta_deg), phi=math.radians(ini.phi_deg),
                      psi=math.radians(ini.psi_deg))
        if ini.kind == "pseudosteady":
            y = physics.pseudosteady(b=ini.b, P=ini.P, radius=radius, g=scene.g, **angles)
        else:
            y = physics.axis_spin(omega=ini.omega, P=ini.P, radius=radius, **angles)
    if scene.model not in ("flexible", "plate"):  # w1 is no state of the rigid disk
        y[P.W1] = y[P.W1DOT] = 0.0
    if scene.contact.law == "coulomb":  # the slip joins the state: given, or a state's velocity beyond rolling
        if ini.kind == "state":
            rolling = physics.initial.rolling_velocity(y[P.PHI], y[P.THETA], y[P.PHIDOT:P.PSIDOT + 1], radius)
            slip = (ini.qdot[0] - rolling[0], ini.qdot[1] - rolling[1])
        else:
            slip = ini.slip
        y = np.concatenate([y, slip])
    if scene.model == "plate":  # the members after the first, at rest undeflected
        y = np.concatenate([y, np.zeros(2 * (len(member_names(scene.plate.modes)) - 1))])
    return y


def default_sample_rate(disk, members=()):
    """20 samples per period of the rolling bending mode, rounded up to 1, 2 or 5 x 10^k Hz.

    The mode's stiff-limit frequency :func:`pipeline.physics.rolling_bending_hz` (84.3 Hz on
    the paper's disk: 2000 Hz), or the highest of the plate model's ``members``' own
    frequencies (:attr:`pipeline.physics.modes.Member.frequency_hz`) if higher.
    """
    return _round_up_125(20.0 * max([physics.rolling_bending_hz(disk)] + [m.frequency_hz for m in members]))


def _round_up_125(target):
    """``target`` (Hz) rounded up to 1, 2 or 5 x 10^k."""
    decade = 10.0 ** math.floor(math.log10(target))
    return next(m * decade for m in (1, 2, 5, 10) if m * decade >= target)


#: With the smooth friction law, theta' is resolved to this fraction of the tanh's width at
#: least: the d1 moment changes by O(1) across one width, so an absolute error in theta' of
#: the width's order would be an O(1) error in the moment (and a knee the step control cannot see).
KNEE_RESOLUTION = 1e-3


def absolute_tolerance(scene, y0, rtol):
    """Per-component atol (state units) of a run at ``rtol``.

    ``rtol`` times each component's scale (R for x1, y1; 1 rad for the angles; the static
    sag m g / K_w for w1, and that times the rolling bending mode's angular frequency for w1';
    the larger of sqrt(g / R) and the starting rates for the rates),
    so errors are relative to each signal's size; with the smooth friction law and d1 > 0
    the atol of theta''s knee coordinate u (the integrator's THETADOT slot) is at most
    ``KNEE_RESOLUTION`` x width: theta' to that fraction of the width w while it slips
    (du / dtheta' = 1), and c / w times finer where it sticks
    (likewise the slip's atol under Coulomb contact is at most ``KNEE_RESOLUTION`` x its width)
    (:mod:`pipeline.physics.coordinates`). The knee coordinate's atol is capped at the width's
    fraction, not at the knee's span in u (1e-3 (w + c)): with the span, the integrator steps
    across theta''s fast passages through the knee at loose tolerances. The resulting errors at
    each rtol are measured by the benchmark (``docs/benchmarks.md``).
    """
    disk = scene.disk
    sag = disk.mass * scene.g / disk.stiffness  # static bending under the weight, m
    omega_n = 2.0 * math.pi * physics.rolling_bending_hz(disk)
    rate = max(math.sqrt(scene.g / disk.R), float(np.max(np.abs(y0[P.PHIDOT:P.PSIDOT + 1]))))
    scales = np.empty(P.N_STATE)
    scales[[P.X1, P.Y1]] = disk.R
    scales[[P.PHI, P.THETA, P.PSI]] = 1.0
    scales[P.W1] = sag
    scales[[P.PHIDOT, P.THETADOT, P.PSIDOT]] = rate
    scales[P.W1DOT] = omega_n * sag
    scales[P.DISSIPATED] = disk.mass * scene.g * disk.R
    atol = rtol * scales
    if scene.friction.sign == "smooth" and scene.dissipation.d[0] > 0.0:
        atol[P.THETADOT] = min(atol[P.THETADOT], KNEE_RESOLUTION * scene.friction.width)
    if scene.contact.law == "coulomb":  # the slip: the friction force moves by mu Fz over a slip width
        atol = np.append(atol, [min(rtol * rate * disk.R, KNEE_RESOLUTION * scene.contact.width)] * 2)
    if scene.model == "plate":  # each member's static deflection under the weight, and that at its own frequency
        members = plate_members(disk, scene.plate.modes, scene.plate.shape)
        sags = [(abs(m.rim) * disk.mass + abs(m.first_moment)) * scene.g / m.stiffness for m in members]
        member_atol = rtol * np.array([(sag, sag * 2.0 * math.pi * m.frequency_hz) for sag, m in zip(sags, members)])
        atol[[P.W1, P.W1DOT]] = member_atol[0]      # the first member's slots, the others after the rolling state
        atol = np.append(atol, member_atol[1:].ravel())
    return atol


def sample_rate(scene):
    """The scene's output sample rate, Hz: ``solver.fs``, or what the later stages read.

    The flexible model: :func:`default_sample_rate`, 20 samples per period of the bending mode;
    the plate model: the same, or of its highest member's own frequency if higher. The quasistatic and rigid models have no bending mode to resolve: 20 samples per period of
    the highest forced frequency the run can reach (:func:`pipeline.model_choice.frequencies_at_stop`),
    rounded up the same way; where that cannot be estimated, the bending mode's rate.
    """
    if scene.solver.fs:
        return float(scene.solver.fs)
    if scene.model == "plate":
        return default_sample_rate(scene.disk, plate_members(scene.disk, scene.plate.modes, scene.plate.shape))
    if choose_model(scene)["used"] != "flexible":
        wobble, _ = frequencies_at_stop(scene)
        if math.isfinite(wobble):
            return _round_up_125(20.0 * wobble)
    return default_sample_rate(scene.disk)


#: Peak working memory of a run per output sample, bytes: the integrator's states, their physical
#: copy and the named signals (tracemalloc peak of the simulate stage over a million samples,
#: 352 bytes, float64 or float32 storage, rounded up); :func:`working_memory_mb` adds one block
#: of the constraint checks (:data:`RESIDUAL_BLOCK` x :data:`RESIDUAL_BLOCK_BYTES`).
BYTES_PER_SAMPLE = 400


def sample_count(t_end, fs):
    """Samples at ``k / fs`` in [0, ``t_end``] (s, Hz), the end included up to rounding."""
    return int(math.floor(t_end * fs + 1e-9)) + 1


def working_memory_mb(scene, fs):
    """Estimated peak working memory of simulating ``scene`` sampled at ``fs`` Hz, MB."""
    return (sample_count(scene.t_end, fs) * BYTES_PER_SAMPLE + RESIDUAL_BLOCK * RESIDUAL_BLOCK_BYTES) / 1e6


def check_working_memory(scene, fs=None):
    """Raise :class:`pipeline.scene.SceneError` when simulating ``scene`` at ``fs`` (Hz; default
    :func:`sample_rate`) would take more working memory than ``solver.max_memory_mb``."""
    fs = float(fs or sample_rate(scene))
    need = working_memory_mb(scene, fs)
    if need > scene.solver.max_memory_mb:
        raise SceneError("t_end", f"{scene.t_end:g} s at {fs:g} Hz needs ~{need:,.0f} MB of working memory "
                         f"({BYTES_PER_SAMPLE} bytes per sample), above solver.max_memory_mb = "
                         f"{scene.solver.max_memory_mb:g}", "shorten t_end, lower the sample rate (--fs or "
                         "solver.fs), or raise solver.max_memory_mb")


def disk_problem(scene, *, fs=None):
    """``scene`` as an integration problem (:class:`pipeline.integrate.driver.Problem`).

    With the model the scene runs with (``auto`` resolved: :func:`pipeline.model_choice.with_model`):
    the start in the integrator's coordinates (theta' as its knee coordinate; under Coulomb contact
    with the smooth stick a start without slip at :func:`pipeline.physics.sticking_slip`), the parameter
    vector, the samples at ``fs`` (Hz; default :func:`sample_rate`) over [0, t_end] and the
    tolerances of ``solver.rtol`` (:func:`absolute_tolerance`).

    Raises
    ------
    pipeline.scene.SceneError
        When the run would take more working memory than ``solver.max_memory_mb``
        (:func:`check_working_memory`), before anything is allocated.
    """
    fs = float(fs or sample_rate(scene))
    check_working_memory(scene, fs)
    scene, _ = with_model(scene)
    p = physics.parameter_vector(scene)
    y = initial_state(scene)
    if p[P.CONTACT] == P.COULOMB and p[P.EXACT_STICK] == 0.0 and y[P.SLIP_X] == y[P.SLIP_Y] == 0.0:
        y[P.SLIP_X], y[P.SLIP_Y] = physics.sticking_slip(y, p)  # a start at rest on the floor, smooth stick
    atol = absolute_tolerance(scene, y, scene.solver.rtol)
    system = PLATE if scene.model == "plate" else DISK
    return driver.Problem(system=system, y0=physics.to_integration(y, p), p=p, t_end=float(scene.t_end),
                          fs=fs, n_samples=sample_count(scene.t_end, fs),
                          rtol=float(scene.solver.rtol), atol=atol)


def simulate(scene, *, fs=None, progress=None):
    """Integrate ``scene`` and sample its motion.

    Parameters
    ----------
    scene : pipeline.scene.Scene
        The disk, dissipation, start, duration and solver settings.
    fs : float, optional
        Output sample rate, Hz. Default: :func:`sample_rate`.
    progress : callable, optional
        Called as ``progress(t, t_end)`` (s) between chunks of compiled steps.

    Returns
    -------
    Trajectory
        Samples up to the stop, whatever stopped it.
    """
    problem = disk_problem(scene, fs=fs)
    stepper = CompiledStepper(disk_loop(scene), method=scene.solver.method, max_steps=scene.solver.max_steps)
    sol = driver.run(problem, stepper, progress=progress)
    traj = trajectory(problem, sol, stats=dict(rtol=problem.rtol, atol=problem.atol.tolist(),
                                               method=scene.solver.method))
    traj.model = choose_model(scene)
    return traj


def trajectory(problem, sol, *, stats=None):
    """The :class:`Trajectory` of a disk problem's :class:`pipeline.integrate.driver.Solution`.

    ``stats``: entries added to the solution's counters and wall times.
    """
    p = problem.p
    signals = sample_signals(physics.to_physical(sol.y, p), p, problem.fs, pieces=sol.pieces)
    stop_reason, t_stop = sol.stop_reason, sol.t_stop
    final_state = physics.to_physical(sol.y_stop, sol.pieces[-1][1])
    residuals = constraint_residuals(signals, p)
    beyond = np.flatnonzero(np.maximum(*residuals) > CONSTRAINT_BOUND)
    if beyond.size:  # the run ends at the last sample within the bound (the start is always kept)
        k = max(int(beyond[0]), 1)
        signals = {name: values[:k] for name, values in signals.items()}
        residuals = tuple(r[:k] for r in residuals)  # causal: the kept samples' residuals are the same
        p_k = next(p_j for j, p_j in reversed(sol.pieces) if j <= k - 1)
        stop_reason, t_stop = "constraint_residual", float(signals["t"][-1])
        final_state = physics.to_physical(sol.y[k - 1], p_k)
    stats_out = dict(sol.stats, compile_s=sol.compile_s, run_s=sol.run_s, **(stats or {}),
                     friction_segments=sol.segments)
    return Trajectory(signals=signals, fs=problem.fs, stop_reason=stop_reason, t_stop=t_stop,
                      final_state=final_state, stats=stats_out,
                      checks=budget_checks(signals, p, residuals=residuals), contact=contact_record(signals, p))


def sample_signals(Y, p, fs, *, pieces=None):
    """The named signals of :class:`Trajectory` from sampled states ``Y`` (n, 11 or 13).

    ``pieces`` lists ``(k, p_k)``, ascending in k: samples from k on were integrated with
    the parameters ``p_k`` (the exact friction law's signs change from segment to segment,
    and the reaction force with them). Default: every sample with ``p``.
    """
    pieces = pieces or [(0, p)]
    plate_model = p[P.MODEL] == P.PLATE
    observe = plate.plate_observe if plate_model else physics.observe
    obs = np.empty((Y.shape[0], 8))
    for (k0, p_k), (k1, _) in zip(pieces, pieces[1:] + [(Y.shape[0], None)]):
        if k1 > k0:
            obs[k0:k1] = observe(Y[k0:k1], p_k)
    s = {"t": np.arange(Y.shape[0]) / fs}
    for name, col in (("x1", P.X1), ("y1", P.Y1), ("phi", P.PHI), ("theta", P.THETA), ("psi", P.PSI),
                      ("w1", P.W1), ("phidot", P.PHIDOT), ("thetadot", P.THETADOT), ("psidot", P.PSIDOT),
                      ("w1dot", P.W1DOT), ("dissipated", P.DISSIPATED), ("slip_x", P.SLIP_X),
                      ("slip_y", P.SLIP_Y)):
        s[name] = Y[:, col].copy() if col < Y.shape[1] and not (plate_model and col >= P.N_STATE) else np.zeros(Y.shape[0])  # no slip: the rolling state
    s["z1"] = obs[:, 7].copy() if plate_model else p[P.RADIUS] * np.sin(s["theta"])
    s["Fx"], s["Fy"], s["Fz"], s["energy"] = obs[:, 0], obs[:, 1], obs[:, 2], obs[:, 3]
    s["x1dot"], s["y1dot"], s["z1dot"] = obs[:, 4], obs[:, 5], obs[:, 6]
    if plate_model:  # the members after the first (which is w1), each after the rolling state
        for k, name in enumerate(physics.vector_members(p)[1:], start=1):
            s[name], s[name + "dot"] = Y[:, P.N_STATE + 2 * k - 2].copy(), Y[:, P.N_STATE + 2 * k - 1].copy()
    elif p[P.MODEL] != P.FLEXIBLE:  # w1 is an output: its static equilibrium (quasistatic) or 0 (rigid)
        s["w1"] = obs[:, 7].copy()
        s["w1dot"] = np.gradient(s["w1"], 1.0 / fs) if s["w1"].size > 1 else np.zeros_like(s["w1"])
    return s


#: Largest constraint residual a sample may have (relative, :func:`constraint_residuals`).
#: Runs keep ~1e-14, round-off; far above it the arithmetic has lost the motion (e.g. an
#: angle so large that its increments fall below its last bit), and the run ends there as
#: ``constraint_residual``, keeping the samples before.
CONSTRAINT_BOUND = 1e-8


#: Samples per block of :func:`constraint_residuals`, and the bytes a sample of a block takes while
#: it lives (the rotation matrices and their products): formed a block at a time, not for the
#: whole run (they took 520 of the 872 bytes a sample a run peaked at before).
RESIDUAL_BLOCK, RESIDUAL_BLOCK_BYTES = 1 << 16, 800


def _rim_shapes(fields, gamma, order):
    """The members' rim shapes' ``order``-th derivative along gamma at angles ``gamma`` (n_members, n)."""
    n = fields[:, P.NODAL_DIAMETERS, None]
    wave = (1j * n) ** order * np.exp(1j * n * gamma[None, :])
    return fields[:, P.RIM, None] * np.where(fields[:, P.TRIG, None] == 1.0, wave.imag, wave.real)


def plate_residuals(s, p):
    """:func:`constraint_residuals` of the plate model, ``(holonomic, rolling)``, shape (n_samples,).

    Formed from the signals apart from the kernel: the lowest rim point gamma* by Newton's method
    on the rim's height ``R sin(theta) sin(gamma + psi) + cos(theta) w_rim(gamma)`` (vectorised),
    |z1 + that height| / R, and the velocity of the material point there, |r1' + omega x rho*
    + n w*'|, over R max|omega| so far.
    """
    fields = np.asarray(p[P.N_PARAMS:]).reshape(-1, P.MEMBER_FIELDS)
    names = ("w1",) + physics.vector_members(p)[1:]
    q = np.array([s[name] for name in names])
    dq = np.array([s["w1dot" if name == "w1" else name + "dot"] for name in names])
    radius, st, ct = p[P.RADIUS], np.sin(s["theta"]), np.cos(s["theta"])
    gamma = -0.5 * np.pi - s["psi"]
    for _ in range(8):
        slope = radius * st * np.cos(gamma + s["psi"]) + ct * np.sum(q * _rim_shapes(fields, gamma, 1), axis=0)
        bend = -radius * st * np.sin(gamma + s["psi"]) + ct * np.sum(q * _rim_shapes(fields, gamma, 2), axis=0)
        gamma = gamma - slope / bend
    arm = np.array([np.cos(gamma), np.sin(gamma)]) * radius          # the rim point in the plate, m
    w_rim = np.sum(q * _rim_shapes(fields, gamma, 0), axis=0)
    w_rate = np.sum(dq * _rim_shapes(fields, gamma, 0), axis=0)
    a, a_dot = rotation_matrix(s["phi"], s["theta"], s["psi"], rates=(s["phidot"], s["thetadot"], s["psidot"]))
    body = np.stack([arm[0], arm[1], w_rim], axis=-1)
    rho = np.einsum("nij,nj->ni", a, body)
    holonomic = np.abs(s["z1"] + rho[:, 2]) / radius
    velocity = (np.stack([s["x1dot"], s["y1dot"], s["z1dot"]], axis=-1) + np.einsum("nij,nj->ni", a_dot, body)
                + a[:, :, 2] * w_rate[:, None])
    omega = np.sqrt(s["phidot"] ** 2 + s["thetadot"] ** 2 + s["psidot"] ** 2)
    speed = radius * np.maximum.accumulate(np.maximum(omega, 1e-300)) if omega.size else omega
    return holonomic, np.max(np.abs(velocity), axis=1, initial=0.0) / speed


def constraint_residuals(s, p):
    """Per-sample residuals of the contact constraints, dimensionless.

    Returns ``(holonomic, rolling)``, arrays of shape (n_samples,): |z1^2 - R^2 (a31^2 + a32^2)| / R^2
    (Eq. 8), and the larger of |(x1' - s_x) z1 - R^2 (a11' a31 + a12' a32)| and its y twin (Eqs. 9-10;
    s the slip, 0 under the rolling law)
    over R z1 max|omega|, the max over the samples so far (so a sample's residual does not depend
    on later ones; A' formed from the partial derivatives of Eq. (4), independently of the kernel).
    """
    if p[P.MODEL] == P.PLATE:
        return plate_residuals(s, p)
    radius = p[P.RADIUS]
    z1 = s["z1"]
    omega = np.sqrt(s["phidot"] ** 2 + s["thetadot"] ** 2 + s["psidot"] ** 2)
    speed = radius * np.maximum.accumulate(np.maximum(omega, 1e-300)) * np.maximum(z1, 1e-300) if omega.size else omega
    holonomic, rolling = np.empty_like(z1), np.empty_like(z1)
    for k in range(0, z1.size, RESIDUAL_BLOCK):
        b = slice(k, k + RESIDUAL_BLOCK)
        a, a_dot = rotation_matrix(s["phi"][b], s["theta"][b], s["psi"][b],
                                   rates=(s["phidot"][b], s["thetadot"][b], s["psidot"][b]))
        holonomic[b] = np.abs(z1[b] ** 2 - radius ** 2 * (a[:, 2, 0] ** 2 + a[:, 2, 1] ** 2)) / radius ** 2
        vx, vy = s["x1dot"][b] - s["slip_x"][b], s["y1dot"][b] - s["slip_y"][b]
        rx = vx * z1[b] - radius ** 2 * (a_dot[:, 0, 0] * a[:, 2, 0] + a_dot[:, 0, 1] * a[:, 2, 1])
        ry = vy * z1[b] - radius ** 2 * (a_dot[:, 1, 0] * a[:, 2, 0] + a_dot[:, 1, 1] * a[:, 2, 1])
        rolling[b] = np.maximum(np.abs(rx), np.abs(ry)) / speed[b]
    return holonomic, rolling


def budget_checks(s, p, *, residuals=None):
    """Largest constraint residuals and energy-budget error along the samples.

    Returns a dict with ``holonomic_residual`` and ``rolling_residual``, the largest of
    :func:`constraint_residuals` (``residuals``: those already formed for ``s``), and
    ``energy_budget_error`` = max |E(t) + W(t) - E(0)| / E(0).
    """
    holonomic, rolling = constraint_residuals(s, p) if residuals is None else residuals
    budget = s["energy"] + s["dissipated"]
    return {
        "holonomic_residual": float(np.max(holonomic, initial=0.0)),
        "rolling_residual": float(np.max(rolling, initial=0.0)),
        "energy_budget_error": float(np.max(np.abs(budget - budget[:1]), initial=0.0) / abs(budget[0])) if budget.size else 0.0,
    }


#: Under Coulomb contact a sample slides where its slip exceeds this many slip widths: there
#: tanh(3) = 0.995, the friction force is on the cone to 0.5 % (within a width, the contact is stuck).
SLIDING_WIDTHS = 3.0
#: Sliding segments listed at most (the count and the totals cover them all).
MAX_SEGMENTS = 500


def sliding_phases(t, slip_x, slip_y, fx, fy, theta, *, width):
    """Where the contact point slides under Coulomb contact, and the work its sliding took.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times, s.
    slip_x, slip_y : ndarray, shape (n,)
        Slip velocity of the material point at P, m/s.
    fx, fy : ndarray, shape (n,)
        Horizontal reaction on the disk, N.
    theta : ndarray, shape (n,)
        Inclination, rad.
    width : float, keyword-only
        The law's slip width, m/s (a sample slides beyond ``SLIDING_WIDTHS`` widths).

    Returns
    -------
    dict
        ``sliding_s`` (total, from the samples), ``sliding_fraction`` of the run, ``first_slide_s``
        and ``first_slide_theta_deg`` (or None), ``n_segments`` and ``segments`` (the first ``MAX_SEGMENTS`` as [start, end] in s),
        ``max_slip_m_s`` and ``sliding_work_J``, the friction's work on the slip, integral of
        -(Fx slip_x + Fy slip_y) dt by the trapezoidal rule over the samples.
    """
    t, slip_x, slip_y, fx, fy, theta = (np.asarray(a, dtype=float) for a in (t, slip_x, slip_y, fx, fy, theta))
    speed = np.hypot(slip_x, slip_y)
    sliding = speed > SLIDING_WIDTHS * width
    edges = np.flatnonzero(np.diff(np.concatenate([[0], sliding.astype(np.int8), [0]])))
    starts, ends = edges[::2], edges[1::2] - 1   # sample indices of each segment's first and last sample
    dt = np.diff(t, prepend=t[:1]) if t.size else t
    power = -(fx * slip_x + fy * slip_y)
    return {
        "sliding_s": float(np.sum(dt[sliding])),
        "sliding_fraction": float(np.mean(sliding)) if t.size else 0.0,
        "first_slide_s": float(t[np.argmax(sliding)]) if sliding.any() else None,
        "first_slide_theta_deg": float(np.degrees(theta[np.argmax(sliding)])) if sliding.any() else None,
        "n_segments": int(starts.size),
        "segments": [[float(t[a]), float(t[b])] for a, b in zip(starts[:MAX_SEGMENTS], ends[:MAX_SEGMENTS])],
        "max_slip_m_s": float(speed.max(initial=0.0)),
        "sliding_work_J": float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t))) if t.size > 1 else 0.0,
    }


def contact_record(s, p):
    """The contact law of a run's signals ``s``, and under Coulomb contact (mu, mu_kinetic, its width in
    m/s and) its sliding phases (:func:`sliding_phases`)."""
    if p[P.CONTACT] != P.COULOMB:
        return {"law": "rolling"}
    return {"law": "coulomb", "mu": float(p[P.MU]), "mu_kinetic": float(p[P.MU_KINETIC]),
            "width_m_s": float(p[P.SLIP_WIDTH]),
            **sliding_phases(s["t"], s["slip_x"], s["slip_y"], s["Fx"], s["Fy"], s["theta"], width=p[P.SLIP_WIDTH])}
