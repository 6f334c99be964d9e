"""Bending modes of a thin, free, circular plate (Kirchhoff theory), from Bessel functions.

A mode with ``n`` nodal diameters and ``s`` nodal circles is
``w(r, theta) = W(r) cos(n theta)``, ``W(r) = J_n(lam r / R) + C I_n(lam r / R)``, with
angular frequency

    omega = lam^2 / R^2 * sqrt(D / (rho h)),   D = E h^3 / (12 (1 - nu^2))

(``h`` the thickness, the scene's ``disk.c``). A free edge has no radial moment and no
Kirchhoff shear. With ``x = lam`` and the shorthands

    a = x^2 J_n + (1 - nu) (x J_n' - n^2 J_n)      b = x^2 I_n - (1 - nu) (x I_n' - n^2 I_n)
    c = x^3 J_n' + n^2 (1 - nu) (x J_n' - J_n)     d = x^3 I_n' - n^2 (1 - nu) (x I_n' - I_n)

the moment condition gives ``C = a / b``, the shear condition ``C = c / d``, so the
eigenvalues are the roots of ``a d - b c = 0`` (Leissa, *Vibration of Plates*, NASA SP-160,
1969, Eq. 2.24). The two ``lam = 0`` solutions of n = 0 and n = 1 (translation, rocking)
are rigid-body motions and are left out. Every ``I_n`` is evaluated exponentially scaled
(``scipy.special.ive``), so nothing overflows for large ``lam``.

Naming follows Leissa: the first elastic root of n = 0 and of n = 1 has one nodal circle
(s = 1), the first root of n >= 2 has none (s = 0). The model's ``w1`` is axisymmetric but
vanishes on the rim, so it is no free-plate mode; the free plate's lowest axisymmetric mode,
(n, s) = (0, 1), is the one that stands for it in the renders.

Values for nu = 0.3 (this module, 5 digits): (2,0) 5.3583, (0,1) 9.0031, (3,0) 12.439,
(1,1) 20.475, (4,0) 21.835, (5,0) 33.495, (2,1) 35.260, (0,2) 38.443; the test compares
them with published tables.
"""
from dataclasses import dataclass

import numpy as np
from scipy import special

#: The free-plate mode that stands for the model's w1 (nodal diameters, nodal circles).
W1_MODE = (0, 1)


@dataclass(frozen=True)
class PlateMode:
    """One free-plate mode: ``n`` nodal diameters, ``s`` nodal circles, eigenvalue ``lam``.

    ``C`` is the ``I_n`` coefficient of the radial shape (``W = J_n + C I_n``), ``rim`` the
    shape's value at the rim ``W(R)`` and ``mass_factor`` = ``int_0^1 W(lam u)^2 u du``
    times the angular integral of ``cos^2(n theta)`` (``2 pi`` for n = 0, ``pi`` otherwise):
    the generalized mass is ``rho h R^2 mass_factor``.
    """

    n: int
    s: int
    lam: float
    rim: float
    mass_factor: float

    @property
    def lam2(self) -> float:
        return self.lam * self.lam

    @property
    def multiplicity(self) -> int:
        """2 for n >= 1 (the cos and sin members), 1 for axisymmetric modes."""
        return 1 if self.n == 0 else 2


def _bessel(n, x):
    """J_n, J_n', I_n / e^x, I_n' / e^x at ``x``."""
    return (special.jv(n, x), special.jvp(n, x), special.ive(n, x),
            0.5 * (special.ive(n - 1, x) + special.ive(n + 1, x)) if n > 0 else special.ive(1, x))


def _abcd(n, x, nu):
    """The boundary-condition terms a, b, c, d of the module docstring (b and d over e^x)."""
    J, Jp, I, Ip = _bessel(n, x)
    a = x * x * J + (1 - nu) * (x * Jp - n * n * J)
    b = x * x * I - (1 - nu) * (x * Ip - n * n * I)
    c = x ** 3 * Jp + n * n * (1 - nu) * (x * Jp - J)
    d = x ** 3 * Ip - n * n * (1 - nu) * (x * Ip - I)
    return a, b, c, d


def frequency_function(lam, n, nu):
    """``(a d - b c) e^-lam``: zero at the free-plate eigenvalues of ``n`` nodal diameters."""
    a, b, c, d = _abcd(n, np.asarray(lam, dtype=float), nu)
    return a * d - b * c


def shape(mode: PlateMode, u, nu):
    """Radial shape ``W(u R) = J_n(lam u) + C I_n(lam u)`` at ``u = r / R`` in [0, 1]."""
    u = np.asarray(u, dtype=float)
    a, b, _, _ = _abcd(mode.n, mode.lam, nu)
    # C I_n(lam u) = (a / (b e^-lam)) * I_n(lam u) e^-lam, written with scaled Bessels.
    return special.jv(mode.n, mode.lam * u) + (a / b) * special.ive(mode.n, mode.lam * u) * np.exp(mode.lam * (u - 1))


def _roots(n, nu, lam_max, step=0.05):
    # Imported when a mode is sought: scipy.optimize takes 0.7 s to load, which every scene's
    # loading would pay (pipeline.schema reads the plate modes' names from this package).
    from scipy import optimize

    x = np.arange(0.5, lam_max + step, step)
    f = frequency_function(x, n, nu)
    idx = np.nonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)[0]
    return [optimize.brentq(frequency_function, x[i], x[i + 1], args=(n, nu), xtol=1e-14, rtol=1e-14)
            for i in idx]


def _make_mode(n, index, lam, nu):
    s = index + 1 if n < 2 else index
    a, b, _, _ = _abcd(n, lam, nu)
    rim = special.jv(n, lam) + (a / b) * special.ive(n, lam)
    probe = PlateMode(n, s, lam, rim, 1.0)
    u, w = np.polynomial.legendre.leggauss(96)
    u = 0.5 * (u + 1)
    radial = 0.5 * np.sum(w * shape(probe, u, nu) ** 2 * u)
    return PlateMode(n, s, float(lam), float(rim), float(radial * (2 * np.pi if n == 0 else np.pi)))


def free_plate_modes(nu, count):
    """The ``count`` lowest elastic free-plate modes for Poisson ratio ``nu``, by eigenvalue.

    Degenerate pairs (n >= 1) count once: a point drive excites one combination of them.
    """
    if not 0 <= nu < 0.5:
        raise ValueError(f"Poisson ratio {nu} outside [0, 0.5)")
    lam_max = 8.0
    while True:
        modes = []
        n = 0
        while n <= lam_max + 2:              # the first root of n nodal diameters lies above ~n
            modes += [_make_mode(n, i, lam, nu) for i, lam in enumerate(_roots(n, nu, lam_max))]
            n += 1
        modes.sort(key=lambda m: m.lam)
        # Only trust the list up to lam_max minus a margin (a root near the top may be missed).
        complete = [m for m in modes if m.lam < lam_max - 0.5]
        if len(complete) >= count:
            return complete[:count]
        lam_max *= 1.5


def plate_frequency_scale(E, rho, nu, R, h):
    """``sqrt(D / (rho h)) / (2 pi R^2)``, Hz: a mode's frequency is this times ``lam^2``."""
    D = E * h ** 3 / (12 * (1 - nu * nu))
    return float(np.sqrt(D / (rho * h)) / (2 * np.pi * R * R))


def find_mode(nu, n, s):
    """The free-plate mode of ``n`` nodal diameters and ``s`` nodal circles (Leissa's naming).

    Raises
    ------
    ValueError
        For (0, 0) and (1, 0), the rigid translation and rocking (no elastic mode), or a negative
        index.
    """
    if n < 0 or s < 0 or (n < 2 and s == 0):
        raise ValueError(f"({n}, {s}) is no elastic free-plate mode: n >= 0, s >= 0, and s >= 1 for n = 0 or 1 "
                         "((0, 0) and (1, 0) are the rigid translation and rocking)")
    index = s - 1 if n < 2 else s
    lam_max = 8.0
    while True:
        roots = _roots(n, nu, lam_max)
        if len(roots) > index and roots[index] < lam_max - 0.5:
            return _make_mode(n, index, roots[index], nu)
        lam_max *= 1.5


def radial_derivatives(mode: PlateMode, u, nu):
    """``W``, ``dW/du``, ``d2W/du2`` of :func:`shape` at ``u = r / R`` (the I_n part scaled as there)."""
    u = np.asarray(u, dtype=float)
    a, b, _, _ = _abcd(mode.n, mode.lam, nu)
    x, lam, coefficient = mode.lam * u, mode.lam, (a / b) * np.exp(-mode.lam)
    return tuple(lam ** k * (special.jvp(mode.n, x, k) + coefficient * special.ivp(mode.n, x, k)) for k in range(3))


#: Gauss-Legendre nodes on [0, 1] of the radial integrals (the shapes are smooth: 96 nodes hold
#: the low modes' integrals to round-off).
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(96)
_U, _W = 0.5 * (_NODES + 1.0), 0.5 * _WEIGHTS


def modal_integrals(radial, n, nu):
    """The dimensionless integrals of a bending shape ``w = W(r / R) cos(n theta)`` (or sin).

    Parameters
    ----------
    radial : callable
        ``radial(u) -> (W, W', W'')`` at ``u = r / R`` (derivatives in u).
    n : int
        Nodal diameters.
    nu : float
        Poisson's ratio.

    Returns
    -------
    first, mass, stiffness : float
        ``int W dA``, ``int w^2 dA`` over R^2, and Kirchhoff's strain energy of unit amplitude
        over D / (2 R^2),
        ``int [(lap w)^2 - 2 (1 - nu) (w_xx w_yy - w_xy^2)] dA`` times R^2: the modal stiffness is
        ``D stiffness / R^2`` and the modal mass ``rho h R^2 mass``.
    """
    W, dW, ddW = radial(_U)
    u = _U
    ring_cos = 2.0 * np.pi if n == 0 else np.pi   # the angular integrals of cos^2 and sin^2 (n theta)
    ring_sin = 0.0 if n == 0 else np.pi
    laplacian = ddW + dW / u - n * n * W / u ** 2
    gauss = ring_cos * ddW * (dW / u - n * n * W / u ** 2) - ring_sin * n * n * (dW / u - W / u ** 2) ** 2
    first = 2.0 * np.pi * np.sum(_W * W * u) if n == 0 else 0.0
    mass = ring_cos * np.sum(_W * W * W * u)
    stiffness = np.sum(_W * (ring_cos * laplacian ** 2 - 2.0 * (1.0 - nu) * gauss) * u)
    return float(first), float(mass), float(stiffness)
