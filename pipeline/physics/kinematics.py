"""Frames, contact point and angular velocity of the disk (3-1-3 Euler angles).

Vectors inside the kernels are 3-tuples of floats (no allocation). Frames, in the
fixed axes (x, y, z):

- ``a1 = (cos phi, sin phi, 0)``, ``a2 = (-sin phi, cos phi, 0)``, ``a3 = e_z``:
  the basis after the first rotation, used by the dissipative moment (Eq. 12);
- ``n = A e3 = sin(theta) sin(phi), -sin(theta) cos(phi), cos(theta))``: the normal;
- ``rho = A (X_P, Y_P, 0) = -R (cos(theta) a2 + sin(theta) e_z)``: from the
  reference centre to the contact point P (material angle gamma_p = -psi).

The angular velocity is ``omega = phi' e_z + theta' a1 + psi' n``.
"""
import math

import numpy as np

from .._numba_cache import kernel


@kernel
def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@kernel
def scale(s, a):
    return (s * a[0], s * a[1], s * a[2])


@kernel
def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@kernel
def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@kernel
def frame(phi, theta, radius):
    """Return ``(a1, a2, n, rho)`` for the angles phi, theta (rad) and radius R (m)."""
    sp, cp = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    a1 = (cp, sp, 0.0)
    a2 = (-sp, cp, 0.0)
    n = (st * sp, -st * cp, ct)
    rho = (radius * ct * sp, -radius * ct * cp, -radius * st)
    return a1, a2, n, rho


def contact_path(x1, y1, phi, theta, radius):
    """The x-y path of the contact point P = r1 + rho (the arm of :func:`frame`), m.

    Parameters
    ----------
    x1, y1 : ndarray, shape (n,)
        The reference centre, m.
    phi, theta : ndarray, shape (n,)
        Heading and inclination, rad.
    radius : float
        Disk radius R, m.

    Returns
    -------
    x, y : ndarray, shape (n,)
        P in the fixed axes, m.
    """
    ct = np.cos(theta)
    return x1 + radius * ct * np.sin(phi), y1 - radius * ct * np.cos(phi)


@kernel
def angular_velocity(a1, n, phidot, thetadot, psidot):
    """omega = phi' e_z + theta' a1 + psi' n, rad/s."""
    return (thetadot * a1[0] + psidot * n[0], thetadot * a1[1] + psidot * n[1], phidot + psidot * n[2])


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def _quarter_turn(rotation, a):
    """d/da of rotation(a): the same rotation advanced by pi/2, without its fixed axis."""
    d = rotation(a + 0.5 * np.pi)
    axis = 2 if rotation is _rz else 0
    d[..., axis, :] = 0.0
    d[..., :, axis] = 0.0
    return d


def rotation_matrix(phi, theta, psi, rates=None):
    """A = Rz(phi) Rx(theta) Rz(psi) of Eq. (4), vectorised over samples.

    Parameters
    ----------
    phi, theta, psi : array_like, shape (n,)
        Euler angles, rad.
    rates : tuple of 3 array_like, optional
        (phi', theta', psi'), rad/s; when given, A' is returned too.

    Returns
    -------
    A : ndarray, shape (n, 3, 3)
    A_dot : ndarray, shape (n, 3, 3)
        Only with ``rates``: dA/dt from the partial derivatives of Eq. (4), 1/s.
    """
    phi, theta, psi = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (phi, theta, psi))
    z1, x, z2 = _rz(phi), _rx(theta), _rz(psi)
    a = z1 @ x @ z2
    if rates is None:
        return a
    dphi, dtheta, dpsi = (np.atleast_1d(np.asarray(r, dtype=float))[:, None, None] for r in rates)
    a_dot = (dphi * (_quarter_turn(_rz, phi) @ x @ z2) + dtheta * (z1 @ _quarter_turn(_rx, theta) @ z2)
             + dpsi * (z1 @ x @ _quarter_turn(_rz, psi)))
    return a, a_dot
