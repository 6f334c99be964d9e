"""The plate model's modal coordinates ("members"): shapes, and their integrals over the disk.

A mode ``(n, s)`` (nodal diameters, nodal circles) gives one member for n = 0 and two, its
``cos(n gamma)`` and ``sin(n gamma)`` members, for n >= 1. A member's deflection is
``w = q f(r, gamma)``; what the equations of motion read of ``f`` are its rim values, its
first moment ``a = rho c int f dA``, its modal mass ``c = rho c int f^2 dA`` and its modal
stiffness ``K``, Kirchhoff's strain energy ``K q^2 / 2`` (:func:`pipeline.physics.free_plate.modal_integrals`):

- ``shape: free``: the free plate's modes (:mod:`pipeline.physics.free_plate`), scaled to a unit
  rim amplitude, so that ``q`` is the rim's deflection (m). Their first moments and the moments
  ``int x f dA`` vanish (they are orthogonal to the rigid translation and rocking); their modal
  stiffness is ``lam^4 D / (rho c R^4)`` times their mass;
- ``shape: paper``: the paper's ``f = 1 - r^2 / R^2`` (only ``(0, 1)``): ``q`` is the centre's
  deflection w1, ``a = m / 2``, ``c = m / 3`` and ``K = K_w`` of Eq. (7), exactly.

Members are orthogonal: distinct (n, member) by the angular integral, distinct s by the free
plate's eigenproblem; the paper's shape is its own only member.
"""
from dataclasses import dataclass

import numpy as np

from .free_plate import find_mode, modal_integrals, radial_derivatives

#: Shapes a plate model may take (``plate.shape``).
SHAPES = ("free", "paper")
TRIGS = ("cos", "sin")


@dataclass(frozen=True)
class Member:
    """One modal coordinate of the plate model (SI).

    Attributes
    ----------
    n, s : int
        Nodal diameters and circles of its mode.
    trig : str
        ``cos`` or ``sin``: f on the rim is ``rim cos(n gamma)`` or ``rim sin(n gamma)``.
    rim : float
        Rim amplitude of f (1, or 0 for the paper's shape).
    first_moment, mass : float
        ``rho c int f dA`` and ``rho c int f^2 dA``, kg.
    stiffness : float
        Modal stiffness, N/m.
    """

    n: int
    s: int
    trig: str
    rim: float
    first_moment: float
    mass: float
    stiffness: float

    @property
    def name(self):
        """The member's signal name (:func:`member_name`)."""
        return member_name(self.n, self.s, self.trig)

    @property
    def label(self):
        """``(0,1)``, ``(2,0) cos``: the mode and member, for people."""
        return f"({self.n},{self.s})" + ("" if self.n == 0 else f" {self.trig}")

    @property
    def frequency_hz(self):
        """sqrt(K / c) / 2 pi: the member's own frequency, the plate floating free, Hz."""
        return float(np.sqrt(self.stiffness / self.mass) / (2.0 * np.pi))


def member_name(n, s, trig):
    """A member's signal name: ``q01`` for (0, 1), ``q20c`` and ``q20s`` for (2, 0)'s cos and sin members."""
    return f"q{n}{s}" + ("" if n == 0 else trig[0])


def member_names(modes):
    """The signal names of the members of ``modes`` (list of (n, s)), in order."""
    return tuple(member_name(n, s, trig) for n, s in modes for trig in TRIGS[:1 if n == 0 else 2])


def plate_members(disk, modes, shape):
    """The members of ``modes`` (list of (n, s)) on ``disk`` (E, rho, nu, R, c), in order.

    Raises
    ------
    ValueError
        For a mode that is no elastic free-plate mode, or the paper's shape with another mode than (0, 1).
    """
    sigma, radius = disk.rho * disk.c, disk.R
    rigidity = disk.E * disk.c ** 3 / (12.0 * (1.0 - disk.nu ** 2))
    members = []
    for n, s in modes:
        if shape == "paper":
            if (n, s) != (0, 1):
                raise ValueError(f"shape paper has the mode (0, 1) only, not ({n}, {s})")
            rim, radial = 0.0, (lambda u: (1.0 - u * u, -2.0 * u, -2.0 + 0.0 * u))
        else:
            mode = find_mode(disk.nu, n, s)
            rim = float(radial_derivatives(mode, 1.0, disk.nu)[0])
            radial = (lambda u, mode=mode, rim=rim: tuple(d / rim for d in radial_derivatives(mode, u, disk.nu)))
        first, mass, stiffness = modal_integrals(radial, n, disk.nu)
        for trig in TRIGS[:1 if n == 0 else 2]:
            members.append(Member(n, s, trig, 1.0 if rim else 0.0, sigma * radius ** 2 * first,
                                  sigma * radius ** 2 * mass, rigidity * stiffness / radius ** 2))
    return tuple(members)
