"""The deformable Euler disk in the paper's terms: parameters, kinematics, dynamics, starts."""
import dataclasses
import math

import numpy as np

from . import parameters as P
from .dynamics import (EVENT_NAMES, JACOBIAN_COLUMNS, SLIDING_JACOBIAN_COLUMNS, STOP_EVENTS, difference_limit, events,
                       mechanical_energy, motion, observe, rhs, sticking_slip)
from .coordinates import knee_offset, knee_rate, knee_zone, to_integration, to_physical
from .friction import SIGN_LAWS
from .initial import axis_spin, from_coordinates, pseudosteady
from .linearize import rigid_limit, rolling_hz
from .modes import TRIGS, member_name, plate_members

__all__ = [
    "EVENT_NAMES", "JACOBIAN_COLUMNS", "SLIDING_JACOBIAN_COLUMNS", "STOP_EVENTS", "difference_limit", "events", "mechanical_energy", "motion",
    "observe", "rhs", "sticking_slip", "knee_offset", "knee_rate", "knee_zone", "to_integration", "to_physical",
    "axis_spin", "from_coordinates", "pseudosteady", "deformable_parameters", "linearized_parameters",
    "member_vector", "parameter_vector", "vector_members",
    "rolling_bending_hz",
]


def parameter_vector(scene):
    """The float64 parameter vector of the compiled kernels for ``scene``.

    Raises
    ------
    ValueError
        When ``scene.model`` is ``auto``: resolve it first (:func:`pipeline.model_choice.with_model`).
    """
    if scene.model not in P.MODELS:
        raise ValueError(f"model: {scene.model!r} is not a kernel's model {P.MODELS}; resolve model: auto first "
                         "(pipeline.model_choice.with_model)")
    p = np.zeros(P.N_PARAMS)
    p[P.MASS] = scene.disk.mass
    p[P.RADIUS] = scene.disk.R
    p[P.GRAVITY] = scene.g
    p[P.STIFFNESS] = scene.disk.stiffness
    p[P.DAMPING] = scene.dissipation.beta
    p[P.D1], p[P.D2], p[P.D3] = scene.dissipation.d
    p[P.ROLLING] = scene.dissipation.rolling_resistance
    p[P.AIR] = scene.dissipation.air_viscosity
    p[P.SIGN_WIDTH] = scene.friction.width
    p[P.CONTACT] = P.CONTACT_LAWS.index(scene.contact.law)
    p[P.MU] = scene.contact.mu or 0.0
    p[P.MU_KINETIC] = scene.contact.mu_kinetic or p[P.MU]
    p[P.SLIP_WIDTH] = scene.contact.width
    p[P.EXACT_STICK] = 1.0 if scene.contact.stick == "exact" else 0.0  # STUCK, PASSING: switching.start
    p[P.THETA_MIN] = math.radians(scene.solver.theta_min_deg)
    p[P.MODEL] = P.MODELS.index(scene.model)
    p[P.SIGN_LAW] = SIGN_LAWS.index(scene.friction.sign)
    p[P.SLIP1] = p[P.SLIP2] = p[P.SLIP3] = 1.0  # set per segment by switching.start / switch
    p[P.KNEE] = knee_offset(p[P.SIGN_LAW], p[P.SIGN_WIDTH], p[P.D1], p[P.GRAVITY], p[P.RADIUS])
    if scene.model == "plate":
        p = np.concatenate([p, member_vector(plate_members(scene.disk, scene.plate.modes, scene.plate.shape),
                                             scene.dissipation.beta, loss_factor=scene.plate.loss_factor)])
        p[P.MEMBERS] = (p.size - P.N_PARAMS) // P.MEMBER_FIELDS
    return p


def vector_members(p):
    """The signal names of the plate model's members in parameter vector ``p`` (none for the other models)."""
    fields = np.asarray(p[P.N_PARAMS:], dtype=float).reshape(-1, P.MEMBER_FIELDS)
    return tuple(member_name(int(f[P.NODAL_DIAMETERS]), int(f[P.NODAL_CIRCLES]), TRIGS[int(f[P.TRIG])]) for f in fields)


def member_vector(members, beta, *, loss_factor=None):
    """The parameter vector's tail for the plate model's ``members`` (:mod:`.modes`), each damped
    by ``beta`` (kg/s), or with a ``loss_factor`` eta by ``eta sqrt(K_k c_k)``:
    :data:`pipeline.physics.parameters.MEMBER_FIELDS` entries per member."""
    damping = [beta if loss_factor is None else loss_factor * np.sqrt(m.stiffness * m.mass) for m in members]
    return np.array([(m.n, TRIGS.index(m.trig), m.rim, m.first_moment, m.mass, m.stiffness, b, m.s)
                     for m, b in zip(members, damping)],
                    dtype=float).ravel()


def deformable_parameters(scene):
    """:func:`parameter_vector` of ``scene`` as the flexible model, whatever model it runs: the
    deformable disk to linearize. (Built from the rigid scene, so that a thick disk's thin-plate
    warning, which is about running the bending mode, is not raised again.)"""
    p = parameter_vector(dataclasses.replace(scene, model="rigid"))
    p[P.MODEL] = P.FLEXIBLE
    return p


def linearized_parameters(scene):
    """The parameter vector the linearizations of ``scene``'s run read: the deformable disk
    (:func:`deformable_parameters`; the quasistatic model follows it to (f_wobble / f_bending)^2),
    and for the rigid model its stiff limit (:func:`pipeline.physics.linearize.rigid_limit`)."""
    p = deformable_parameters(scene)
    return rigid_limit(p) if scene.model == "rigid" else p


def rolling_bending_hz(disk):
    """The bending mode of ``disk`` rolling with theta free, stiff limit: sqrt(K_w / (2m/15)) / 2 pi, Hz.

    The frequency scale of the bending mode (``docs/model.md``, "The bending mode's reference
    frequencies"); :func:`pipeline.physics.linearize.reference_frequencies` gives the others.
    """
    p = np.zeros(P.N_PARAMS)
    p[P.MASS], p[P.STIFFNESS] = disk.mass, disk.stiffness
    return rolling_hz(p)
