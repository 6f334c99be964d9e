"""The dissipation laws of real disks beside the paper's constant moments: rolling resistance
and the viscous air layer under the disk.

Both act on the tangential part of the angular velocity, omega_t = (omega.a1, omega.a2) (a1 the
rim's tangent at P, a2 = e_z x a1), the rotation that rolls and tips the disk about P; the spin
about the vertical (omega.a3, pivoting) is left to d3. ``docs/model.md`` derives them, their
power and their late-time asymptotics.

* Rolling resistance (lever arm delta, m): the contact's pressure centre moves ahead of P by
  delta, a moment of magnitude delta Fz against omega_t, ``-delta Fz omega_t / |omega_t|``
  (power delta Fz |omega_t|). The direction is regularised like sgn() in Eq. (11)
  (:func:`pipeline.physics.friction.smooth_direction`).
* Air layer (viscosity mu, Pa s): Moffatt's (2000) lubrication estimate of the squeeze flow
  in the gap of height ~ R theta, a viscous moment ``-c(theta) omega_t`` with
  ``c = (pi / 4) mu R^3 / sin^3(theta)`` (N m s), whose power c |omega_t|^2 in steady small-angle
  rolling (|omega_t| = Omega theta, Omega^2 theta = 4 g / R) is his pi mu g R^2 / theta^2. Valid
  at small theta only, where the gap is thin.
"""
import math

from .._numba_cache import kernel

#: Moffatt's prefactor: c(theta) = AIR_LAYER mu R^3 / sin^3(theta).
AIR_LAYER = 0.25 * math.pi


@kernel
def air_layer_damping(viscosity, radius, st):
    """c(theta) = (pi / 4) mu R^3 / sin^3(theta), N m s: the air layer's moment per unit omega_t
    (``viscosity`` mu in Pa s, ``radius`` R in m, ``st`` = sin(theta))."""
    if viscosity == 0.0:
        return 0.0
    return AIR_LAYER * viscosity * radius ** 3 / st ** 3
