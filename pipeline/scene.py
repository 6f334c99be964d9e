"""Scenes: the schema, YAML loading (numbers as people write them) and validation.

A scene is a YAML mapping. The project's scenes live in ``params.yaml`` under a
top-level ``scenes:`` mapping (name -> scene); a single scene can also be a file of
its own. :func:`load_scene` takes either, applies ``key.path=value`` overrides (the
CLI's ``--set``) to the raw mapping, and validates it into a frozen :class:`Scene`
whose floats are all SI.

Every problem is reported as one :class:`SceneError` whose message is a single line,
``<field path>: <what is wrong>; <how to fix>`` (prefixed by the file it came from
when there is one).

Conventions of the schema:

* a key whose value is ``null`` counts as absent (so ``--set initial.b=null``
  removes ``b``, and ``solver.fs: null`` means "choose it later");
* numbers may be written as strings that ``float()`` parses, because YAML 1.1 loads
  ``193e9`` and ``1.5e3`` as strings; ``nan``/``inf`` are refused everywhere;
* ``analysis`` and ``audio`` are free-form (checked only to be a mapping or a list of
  plain JSON data) and are kept for the later stages.
"""
from __future__ import annotations

import copy
import difflib
import math
import numbers
import os
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from .integrate.rk import METHODS as SOLVER_METHODS
from .physics.initial import rolling_velocity
from .physics.parameters import MODELS as PHYSICS_MODELS
from .physics.friction import DEFAULT_WIDTH as DEFAULT_SIGN_WIDTH, SIGN_LAWS

__all__ = [
    "DEFAULT_SIGN_WIDTH",
    "INITIAL_KINDS",
    "MODELS",
    "PAPER_SCENE",
    "SIGN_LAWS",
    "THICK_DISK_RATIO",
    "Disk",
    "Dissipation",
    "Friction",
    "Initial",
    "Scene",
    "SceneError",
    "Solver",
    "load_scene",
    "scene_from_dict",
    "scene_names",
]

MODELS = PHYSICS_MODELS
INITIAL_KINDS = ("pseudosteady", "axis_spin", "state")
THICK_DISK_RATIO = 0.1      # c/R above which the thin-plate model is questionable

#: The paper's pseudosteady scene (Villanueva & Epstein 2005, Sec. III A, Figs. 3-7) as a plain
#: mapping: the reference that tests, stress studies and examples vary.
PAPER_SCENE = {
    "disk": {"E": 193e9, "rho": 7860, "nu": 0.30, "R": 0.5, "c": 0.01},
    "g": 9.81,
    "dissipation": {"d": [30, 3, 0], "beta": 100},
    "initial": {"kind": "pseudosteady", "theta_deg": 20, "b": 0.0, "P": [1.0, 1.0], "phi_deg": 0, "psi_deg": 0},
    "t_end": 16,
}
Z1_TOLERANCE = 1e-9
VELOCITY_TOLERANCE = 1e-6  # times R max|rate|: state starts must roll         # |z1 - R sin(theta)| allowed in a 'state' start, in units of R

DEFAULT_G = 9.81
DEFAULT_MU = (0.2, 0.3, 0.5)


# --------------------------------------------------------------------------- errors


class SceneError(ValueError):
    """One line: '<field path>: <what is wrong>; <how to fix>'.

    ``SceneError(path, problem, fix)`` builds that line; ``SceneError(message)`` takes
    a ready one. ``path``, ``problem``, ``fix`` and ``source`` (the file, if any) are
    kept as attributes.
    """

    def __init__(self, path: str, problem: str | None = None, fix: str | None = None,
                 *, source: str | None = None):
        self.path = path
        self.problem = problem
        self.fix = fix
        self.source = source
        if problem is None:
            message = path
        else:
            message = f"{path}: {problem}" if path else problem
            if fix:
                message += f"; {fix}"
        if source:
            message = f"{source}: {message}"
        super().__init__(" ".join(str(message).split()))

    def _within(self, source: str | None, path_prefix: str = "", note: str = "") -> SceneError:
        """The same error, seen from a file (and a place inside it)."""
        if self.problem is None:
            return SceneError(str(self), source=source)
        path = path_prefix + self.path if self.path else path_prefix.rstrip(".")
        return SceneError(path, self.problem + note, self.fix, source=source)


def _show(value: Any) -> str:
    """A short, one-line rendering of a user's value for a message."""
    if isinstance(value, float):
        text = repr(value)
    elif isinstance(value, Mapping):
        text = "a mapping"
    else:
        text = repr(value)
    text = " ".join(text.split())
    return text if len(text) <= 40 else text[:37] + "..."


def _kind_of(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, (list, tuple)):
        return "a list"
    if isinstance(value, str):
        return f"the string {_show(value)}"
    return f"{_show(value)} ({type(value).__name__})"


def _suggest(key: Any, candidates: Sequence[str]) -> str | None:
    key = str(key)
    for cand in candidates:
        if cand.lower() == key.lower():
            return cand
    close = difflib.get_close_matches(key, list(candidates), n=1, cutoff=0.6)
    return close[0] if close else None


def _did_you_mean(key: Any, candidates: Sequence[str], noun: str = "allowed") -> str:
    guess = _suggest(key, candidates)
    if guess is not None:
        return f"did you mean '{guess}'?"
    return f"{noun}: {', '.join(candidates) if candidates else '(none)'}"


def _join(path: str, key: Any) -> str:
    return f"{path}.{key}" if path else str(key)


# ------------------------------------------------------------------ the dataclasses


@dataclass(frozen=True, kw_only=True)
class Disk:
    """Material and geometry: E (Pa), rho (kg/m^3), nu (-), R (m), c (thickness, m)."""

    E: float
    rho: float
    nu: float
    R: float
    c: float

    @property
    def mass(self) -> float:
        """m = rho c pi R^2, kg."""
        return self.rho * self.c * math.pi * self.R ** 2

    @property
    def stiffness(self) -> float:
        """K_w = 2 pi E c^3 / (3 (1 - nu) R^2), N/m (Eq. 7)."""
        return 2.0 * math.pi * self.E * self.c ** 3 / (3.0 * (1.0 - self.nu) * self.R ** 2)

    @property
    def k(self) -> float:
        """k = sqrt(E nu / (rho c R)), 1/s: the paper's time scale (Eq. 20).

        Defined only for nu > 0 (38383 1/s for the paper's steel disk).
        """
        arg = self.E * self.nu / (self.rho * self.c * self.R)
        if not arg > 0.0:
            raise ValueError(f"k = sqrt(E nu / (rho c R)) is undefined for nu = {self.nu!r} <= 0")
        return math.sqrt(arg)

    def to_dict(self) -> dict:
        return {"E": self.E, "rho": self.rho, "nu": self.nu, "R": self.R, "c": self.c}


@dataclass(frozen=True, kw_only=True)
class Dissipation:
    """Dissipative moments d = (d1, d2, d3) in N m (Eq. 11) and structural damping beta, kg/s."""

    d: tuple[float, float, float]
    beta: float

    def to_dict(self) -> dict:
        return {"d": list(self.d), "beta": self.beta}


_KIND_KEYS: dict[str, tuple[str, ...]] = {
    "pseudosteady": ("theta_deg", "b", "P", "phi_deg", "psi_deg"),
    "axis_spin": ("theta_deg", "omega", "P", "phi_deg", "psi_deg"),
    "state": ("q", "qdot"),
}
_INITIAL_KEYS = ("kind", "theta_deg", "b", "P", "phi_deg", "psi_deg", "omega", "q", "qdot")


@dataclass(frozen=True, kw_only=True)
class Initial:
    """How the run starts; fields the kind does not use are None.

    * ``pseudosteady``: theta_deg, b (m), P = (x, y) on the floor (m), phi_deg, psi_deg.
    * ``axis_spin``: theta_deg, omega (rad/s, about the axis from P to the centre), P,
      phi_deg, psi_deg.
    * ``state``: q = (x1, y1, z1, phi, theta, psi, w1) and qdot, SI and radians.
    """

    kind: str
    theta_deg: float | None = None
    b: float | None = None
    P: tuple[float, float] | None = None
    phi_deg: float | None = None
    psi_deg: float | None = None
    omega: float | None = None
    q: tuple[float, ...] | None = None
    qdot: tuple[float, ...] | None = None

    def to_dict(self) -> dict:
        out: dict[str, Any] = {"kind": self.kind}
        for key in _KIND_KEYS[self.kind]:
            value = getattr(self, key)
            out[key] = list(value) if isinstance(value, tuple) else value
        return out


@dataclass(frozen=True, kw_only=True)
class Friction:
    """Treatment of sgn() in Eq. (11): a law in SIGN_LAWS and its width (rad/s)."""

    sign: str = "smooth"
    width: float = DEFAULT_SIGN_WIDTH

    def to_dict(self) -> dict:
        return {"sign": self.sign, "width": self.width}


@dataclass(frozen=True, kw_only=True)
class Solver:
    """Integrator settings: rtol, fs (Hz; None = chosen from the disk), stop angle, step cap,
    and the method (``auto``: DOP853, switching to Rodas5P where the motion is stiff)."""

    rtol: float = 1e-10
    fs: float | None = None
    theta_min_deg: float = 1.0
    max_steps: int = 20_000_000
    method: str = "auto"

    def to_dict(self) -> dict:
        return {"rtol": self.rtol, "fs": self.fs, "theta_min_deg": self.theta_min_deg,
                "max_steps": self.max_steps, "method": self.method}


@dataclass(frozen=True, kw_only=True)
class Scene:
    """One fully resolved, validated scene (all SI)."""

    name: str
    disk: Disk
    g: float = DEFAULT_G
    dissipation: Dissipation
    initial: Initial
    t_end: float
    friction: Friction = Friction()
    solver: Solver = Solver()
    model: str = "flexible"
    mu: tuple[float, ...] = DEFAULT_MU
    analysis: Any = None
    audio: Any = None

    def to_dict(self) -> dict:
        """The resolved scene as plain JSON-serialisable data (lists, not tuples).

        ``scene_from_dict(s.to_dict(), name=s.name) == s``.
        """
        return {
            "name": self.name,
            "model": self.model,
            "disk": self.disk.to_dict(),
            "g": self.g,
            "dissipation": self.dissipation.to_dict(),
            "initial": self.initial.to_dict(),
            "t_end": self.t_end,
            "friction": self.friction.to_dict(),
            "solver": self.solver.to_dict(),
            "mu": list(self.mu),
            "analysis": copy.deepcopy(self.analysis),
            "audio": copy.deepcopy(self.audio),
        }


# ------------------------------------------------------------------------ the schema

_HELP = {
    "name": "give the scene's name as a string (it must match the scene's key)",
    "model": f"give one of {', '.join(repr(m) for m in MODELS)}",
    "disk": "give a mapping with E (Pa), rho (kg/m^3), nu, R (m), c (m)",
    "disk.E": "give Young's modulus in Pa, e.g. 193e9",
    "disk.rho": "give the density in kg/m^3, e.g. 7860",
    "disk.nu": "give Poisson's ratio, strictly between -1 and 0.5, e.g. 0.30",
    "disk.R": "give the disk radius in m, e.g. 0.5",
    "disk.c": "give the disk thickness in m, e.g. 0.01",
    "g": "give the gravitational acceleration in m/s^2, e.g. 9.81",
    "dissipation": "give a mapping with d: [d1, d2, d3] (N m) and beta (kg/s)",
    "dissipation.d": "give three dissipative moments [d1, d2, d3] >= 0 in N m, e.g. [30, 3, 0]",
    "dissipation.beta": "give the structural damping >= 0 in kg/s, e.g. 100",
    "initial": "give a mapping with kind (pseudosteady, axis_spin or state) and the fields it needs",
    "initial.kind": f"give one of {', '.join(repr(k) for k in INITIAL_KINDS)}",
    "initial.theta_deg": "give the initial tilt in degrees, strictly between 0 and 90, e.g. 20",
    "initial.b": "give the pseudosteady parameter b in m, e.g. 0",
    "initial.P": "give the initial contact point on the floor as [x, y] in m, e.g. [1, 1]",
    "initial.phi_deg": "give the precession angle phi in degrees, e.g. 0",
    "initial.psi_deg": "give the spin angle psi in degrees, e.g. 0",
    "initial.omega": ("give the non-zero spin rate about the axis from P to the centre "
                      "in rad/s, e.g. -1.5"),
    "initial.q": "give 7 numbers [x1, y1, z1, phi, theta, psi, w1] in m and rad",
    "initial.qdot": "give 7 rates [x1', y1', z1', phi', theta', psi', w1'] in m/s and rad/s",
    "t_end": "give the simulated time in s, > 0, e.g. 16",
    "friction": "give a mapping with sign and width",
    "friction.sign": f"give one of {', '.join(repr(s) for s in SIGN_LAWS)}",
    "friction.width": f"give the sgn() regularisation width in rad/s, > 0, e.g. {DEFAULT_SIGN_WIDTH:g}",
    "solver": "give a mapping with rtol, fs, theta_min_deg, max_steps, method",
    "solver.rtol": "give a relative tolerance in (0, 1e-2], e.g. 1e-10",
    "solver.fs": "give the sample rate in Hz (> 0), or null to choose it from the disk",
    "solver.theta_min_deg": "give the stop angle in degrees, in [0, 90), e.g. 1",
    "solver.max_steps": "give a positive whole number of steps, e.g. 20000000",
    "solver.method": "choose auto, dop853 or rodas5p",
    "mu": "give a list of friction coefficients > 0, e.g. [0.2, 0.3, 0.5]",
    "analysis": "give a mapping or a list of plain data (or leave it out)",
    "audio": "give a mapping or a list of plain data (or leave it out)",
}

_FREE = object()  # a section whose contents are free-form
_SCHEMA: dict[str, Any] = {
    "name": None,
    "model": None,
    "disk": ("E", "rho", "nu", "R", "c"),
    "g": None,
    "dissipation": ("d", "beta"),
    "initial": _INITIAL_KEYS,
    "t_end": None,
    "friction": ("sign", "width"),
    "solver": ("rtol", "fs", "theta_min_deg", "max_steps", "method"),
    "mu": None,
    "analysis": _FREE,
    "audio": _FREE,
}
_LIST_FIELDS = {"dissipation.d", "initial.P", "initial.q", "initial.qdot", "mu"}
_MISSING = object()
_ABSENT = object()  # a key that is not given (or null) where a default applies


# ------------------------------------------------------------- validation helpers


def _check_keys(mapping: Mapping, allowed: Sequence[str], path: str) -> None:
    for key in mapping:
        if key not in allowed:
            raise SceneError(_join(path, key), "unknown key", _did_you_mean(key, allowed))


def _section(data: Mapping, key: str, *, required: bool) -> Mapping:
    value = data.get(key)
    if value is None:
        if required:
            raise SceneError(key, "missing", _HELP[key])
        return {}
    if not isinstance(value, Mapping):
        raise SceneError(key, f"expected a mapping, got {_kind_of(value)}", _HELP[key])
    _check_keys(value, _SCHEMA[key], key)
    return value


def as_number(value: Any, path: str, fix: str) -> float:
    """A finite float from a number or a numeric string; anything else is an error."""
    if isinstance(value, bool) or value is None:
        raise SceneError(path, f"expected a number, got {_kind_of(value)}", fix)
    if isinstance(value, numbers.Real):
        x = float(value)
    elif isinstance(value, str):
        try:
            x = float(value.strip())
        except ValueError:
            raise SceneError(path, f"expected a number in SI units, got {_show(value)}", fix) from None
    else:
        raise SceneError(path, f"expected a number, got {_kind_of(value)}", fix)
    if not math.isfinite(x):
        raise SceneError(path, f"must be a finite number, got {_show(value)}", fix)
    return x


def _lookup(data: Mapping, key: str, section: str, default: Any) -> tuple[str, str, Any]:
    """``(path, fix, value)`` of ``data[key]``; value ``_ABSENT`` when missing and a default exists."""
    path = _join(section, key)
    fix = _HELP[path]
    value = data.get(key)
    if value is None:
        if default is _MISSING:
            raise SceneError(path, "missing", fix)
        return path, fix, _ABSENT
    return path, fix, value


def _number(data: Mapping, key: str, section: str = "", *, default: Any = _MISSING,
            check=None, rule: str = "") -> float | None:
    """Read ``data[key]`` as a finite float; ``check(x)`` False -> 'must be <rule>'."""
    path, fix, value = _lookup(data, key, section, default)
    if value is _ABSENT:
        return default
    x = as_number(value, path, fix)
    if check is not None and not check(x):
        raise SceneError(path, f"must be {rule}, got {_show(x)}", fix)
    return x


def _vector(data: Mapping, key: str, section: str, n: int | None, *, default: Any = _MISSING,
            check=None, rule: str = "") -> tuple[float, ...] | None:
    """Read a list of finite floats (exactly ``n`` of them unless n is None)."""
    path, fix, value = _lookup(data, key, section, default)
    if value is _ABSENT:
        return default
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Sequence):
        raise SceneError(path, f"expected a list, got {_kind_of(value)}", fix)
    if n is not None and len(value) != n:
        raise SceneError(path, f"expected {n} values, got {len(value)}", fix)
    if n is None and len(value) == 0:
        raise SceneError(path, "expected at least one value, got an empty list", fix)
    out = []
    for i, item in enumerate(value):
        x = as_number(item, f"{path}[{i}]", fix)
        if check is not None and not check(x):
            raise SceneError(f"{path}[{i}]", f"must be {rule}, got {_show(x)}", fix)
        out.append(x)
    return tuple(out)


def _choice(data: Mapping, key: str, section: str, choices: Sequence[str], *,
            default: Any = _MISSING) -> str:
    path, fix, value = _lookup(data, key, section, default)
    if value is _ABSENT:
        return default
    if not isinstance(value, str):
        raise SceneError(path, f"expected a string, got {_kind_of(value)}", fix)
    if value not in choices:
        guess = _suggest(value, choices)
        fix = f"did you mean '{guess}'? ({fix})" if guess else fix
        raise SceneError(path, f"unknown value {_show(value)}", fix)
    return value


def _whole_number(data: Mapping, key: str, section: str, *, default: int) -> int:
    path = _join(section, key)
    fix = _HELP[path]
    value = data.get(key)
    if value is None:
        return default
    x = as_number(value, path, fix)    # also takes 2e7 and "2e7"
    if not x.is_integer():
        raise SceneError(path, f"must be a whole number, got {_show(value)}", fix)
    n = int(x)
    if n <= 0:
        raise SceneError(path, f"must be positive, got {n}", fix)
    return n


def _plain(value: Any, path: str) -> Any:
    """A deep copy of free-form data, checked to be plain JSON (str keys, finite numbers)."""
    fix = "use only strings, numbers, booleans, null, lists and mappings with string keys"
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        x = float(value)
        if not math.isfinite(x):
            raise SceneError(path, f"must be a finite number, got {_show(value)}", fix)
        return x
    if isinstance(value, Mapping):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise SceneError(_join(path, k), f"key {_show(k)} is not a string", "quote the key")
            out[k] = _plain(v, _join(path, k))
        return out
    if isinstance(value, (list, tuple)):
        return [_plain(v, f"{path}[{i}]") for i, v in enumerate(value)]
    raise SceneError(path, f"unsupported value {_kind_of(value)}", "quote it, or " + fix)


def _free(data: Mapping, key: str) -> Any:
    value = data.get(key)
    if value is None:
        return None
    if not isinstance(value, (Mapping, list, tuple)):
        raise SceneError(key, f"expected a mapping or a list, got {_kind_of(value)}", _HELP[key])
    return _plain(value, key)


# ----------------------------------------------------------------------- sections


def _disk(data: Mapping) -> Disk:
    s = _section(data, "disk", required=True)
    pos = dict(check=lambda x: x > 0.0, rule="> 0")
    return Disk(
        E=_number(s, "E", "disk", **pos),
        rho=_number(s, "rho", "disk", **pos),
        nu=_number(s, "nu", "disk", check=lambda x: -1.0 < x < 0.5, rule="in (-1, 0.5)"),
        R=_number(s, "R", "disk", **pos),
        c=_number(s, "c", "disk", **pos),
    )


def _dissipation(data: Mapping) -> Dissipation:
    s = _section(data, "dissipation", required=True)
    return Dissipation(
        d=_vector(s, "d", "dissipation", 3, check=lambda x: x >= 0.0, rule=">= 0"),
        beta=_number(s, "beta", "dissipation", check=lambda x: x >= 0.0, rule=">= 0"),
    )


def _tilt(s: Mapping) -> float:
    return _number(s, "theta_deg", "initial", check=lambda x: 0.0 < x < 90.0,
                   rule="strictly between 0 and 90")


def _initial(data: Mapping, disk: Disk) -> Initial:
    s = _section(data, "initial", required=True)
    kind = _choice(s, "kind", "initial", INITIAL_KINDS)
    used = _KIND_KEYS[kind]
    for key, value in s.items():
        if key != "kind" and key not in used and value is not None:
            raise SceneError(f"initial.{key}", f"not used by kind '{kind}'",
                             f"remove it ({kind} takes {', '.join(used)})")
    if kind == "state":
        q = _vector(s, "q", "initial", 7)
        qdot = _vector(s, "qdot", "initial", 7)
        theta = q[4]
        if not 0.0 < theta < math.pi / 2:
            raise SceneError("initial.q[4]", f"theta must be in (0, pi/2) rad, got {_show(theta)}",
                             "give the tilt in radians, e.g. 0.349 for 20 degrees")
        z1 = disk.R * math.sin(theta)
        if abs(q[2] - z1) > Z1_TOLERANCE * disk.R:
            raise SceneError("initial.q[2]",
                             f"z1 = {q[2]!r} m breaks the contact constraint z1 = R sin(theta)",
                             f"set q[2] to {z1!r} (R = {disk.R!r} m, theta = q[4] = {theta!r} rad)")
        velocity = rolling_velocity(q[3], theta, qdot[3:6], disk.R)
        mismatch = max(abs(a - b) for a, b in zip(qdot[:3], velocity))
        if mismatch > VELOCITY_TOLERANCE * (disk.R * max(abs(r) for r in qdot[3:6]) + 1e-300):
            raise SceneError("initial.qdot[0:3]",
                             f"x1', y1', z1' = {list(qdot[:3])} m/s break the rolling constraint",
                             f"set them to {[float(v) for v in velocity]} (r1' = rho x omega)")
        return Initial(kind=kind, q=q, qdot=qdot)

    theta_deg = _tilt(s)
    common = dict(
        theta_deg=theta_deg,
        P=_vector(s, "P", "initial", 2, default=(0.0, 0.0)),
        phi_deg=_number(s, "phi_deg", "initial", default=0.0),
        psi_deg=_number(s, "psi_deg", "initial", default=0.0),
    )
    if kind == "pseudosteady":
        b = _number(s, "b", "initial", default=0.0)
        bound = -disk.R * math.cos(math.radians(theta_deg)) / 6.0
        if not b > bound:
            raise SceneError(
                "initial.b",
                f"must be > -R cos(theta)/6 = {bound:.6g} m (R = {disk.R:g} m, "
                f"theta_deg = {theta_deg:g}) for a pseudosteady start, got {_show(b)}",
                "raise b above that bound (e.g. 0)")
        return Initial(kind=kind, b=b, **common)
    omega = _number(s, "omega", "initial", check=lambda x: x != 0.0, rule="non-zero")
    return Initial(kind=kind, omega=omega, **common)


def _friction(data: Mapping) -> Friction:
    s = _section(data, "friction", required=False)
    return Friction(
        sign=_choice(s, "sign", "friction", SIGN_LAWS, default="smooth"),
        width=_number(s, "width", "friction", default=DEFAULT_SIGN_WIDTH,
                      check=lambda x: x > 0.0, rule="> 0"),
    )


def _solver(data: Mapping) -> Solver:
    s = _section(data, "solver", required=False)
    return Solver(
        rtol=_number(s, "rtol", "solver", default=1e-10,
                     check=lambda x: 0.0 < x <= 1e-2, rule="in (0, 1e-2]"),
        fs=_number(s, "fs", "solver", default=None, check=lambda x: x > 0.0, rule="> 0"),
        theta_min_deg=_number(s, "theta_min_deg", "solver", default=1.0,
                              check=lambda x: 0.0 <= x < 90.0, rule="in [0, 90)"),
        max_steps=_whole_number(s, "max_steps", "solver", default=20_000_000),
        method=_choice(s, "method", "solver", SOLVER_METHODS, default="auto"),
    )


def scene_from_dict(data: Mapping, *, name: str) -> Scene:
    """Validate one raw scene mapping (as loaded from YAML) into a :class:`Scene`.

    Raises :class:`SceneError` on the first problem; warns (UserWarning) for a thick
    disk, c/R > 0.1.
    """
    if not isinstance(data, Mapping):
        raise SceneError("", f"a scene must be a mapping, got {_kind_of(data)}",
                         "give a mapping with disk, dissipation, initial, t_end, ...")
    if not isinstance(name, str) or not name:
        raise SceneError("name", f"expected a non-empty string, got {_kind_of(name)}", _HELP["name"])
    if isinstance(data.get("scenes"), Mapping):
        raise SceneError("scenes", "unknown key (this looks like a params file, not one scene)",
                         "pass a scene's name (and params=) or a file holding one scene")
    _check_keys(data, tuple(_SCHEMA), "")
    given = data.get("name")
    if given is not None and given != name:
        raise SceneError("name", f"{_show(given)} does not match the scene's name {name!r}",
                         "remove the key or make the two agree")
    model = _choice(data, "model", "", MODELS, default="flexible")
    disk = _disk(data)
    g = _number(data, "g", default=DEFAULT_G, check=lambda x: x > 0.0, rule="> 0")
    dissipation = _dissipation(data)
    initial = _initial(data, disk)
    t_end = _number(data, "t_end", check=lambda x: x > 0.0, rule="> 0")
    friction = _friction(data)
    solver = _solver(data)
    mu = _vector(data, "mu", "", None, default=DEFAULT_MU, check=lambda x: x > 0.0, rule="> 0")
    analysis = _free(data, "analysis")
    audio = _free(data, "audio")

    if disk.c / disk.R > THICK_DISK_RATIO:
        warnings.warn(
            f"scene {name!r}: disk.c: c/R = {disk.c / disk.R:.3g} > {THICK_DISK_RATIO:g} is a thick "
            "disk; the thin-plate bending model (Eq. 7) may not hold",
            UserWarning, stacklevel=2)

    return Scene(name=name, model=model, disk=disk, g=g, dissipation=dissipation,
                 initial=initial, t_end=t_end, friction=friction, solver=solver, mu=mu,
                 analysis=analysis, audio=audio)


# ------------------------------------------------------------------------- YAML


class _Loader(yaml.SafeLoader):
    """Safe loader that refuses duplicate keys (PyYAML silently keeps the last one)."""


def _construct_mapping(loader: _Loader, node: yaml.MappingNode, deep: bool = False):
    seen = set()
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=True)
        try:
            duplicate = key in seen
            seen.add(key)
        except TypeError:       # unhashable key: let PyYAML report it
            break
        if duplicate:
            raise yaml.constructor.ConstructorError(
                "while constructing a mapping", node.start_mark,
                f"found duplicate key {key!r}", key_node.start_mark)
    return loader.construct_mapping(node, deep=deep)


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _parse_yaml(text: str, where: str) -> Any:
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        what = err.problem or err.context or "syntax error"
        if mark is None:
            raise SceneError(where, f"malformed YAML ({what})", "fix the YAML syntax") from None
        line, col = mark.line + 1, mark.column + 1
        raise SceneError(f"{where}:{line}", f"malformed YAML at line {line}, column {col} ({what})",
                         "fix the YAML there (indentation, ':' after keys, quoting)") from None
    except yaml.YAMLError as err:
        raise SceneError(where, f"malformed YAML ({err})", "fix the YAML syntax") from None


def _read_yaml(path: Path) -> Any:
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        reason = getattr(err, "strerror", None) or str(err)
        raise SceneError(str(path), f"cannot read the file ({reason})",
                         "check the path and its permissions") from None
    return _parse_yaml(text, str(path))


def _yaml_files_near(path: Path) -> str:
    folder = path.parent if str(path.parent) else Path(".")
    try:
        found = sorted(p.name for p in folder.iterdir()
                       if p.suffix in (".yaml", ".yml") and p.is_file())
    except OSError:
        found = []
    if not found:
        return f"no YAML files in {folder}"
    shown = ", ".join(found[:10]) + (", ..." if len(found) > 10 else "")
    return f"YAML files in {folder}: {shown}"


def _params_scenes(params: Path) -> Mapping:
    if not params.is_file():
        raise SceneError(str(params), "params file not found",
                         f"run from the project root or pass params=; {_yaml_files_near(params)}")
    data = _read_yaml(params)
    if not isinstance(data, Mapping):
        raise SceneError(str(params), f"top level must be a mapping, got {_kind_of(data)}",
                         "give a mapping with a 'scenes:' mapping of name -> scene")
    scenes = data.get("scenes")
    if scenes is None:
        raise SceneError("scenes", "missing", "add a top-level 'scenes:' mapping of name -> scene",
                         source=str(params))
    if not isinstance(scenes, Mapping):
        raise SceneError("scenes", f"expected a mapping of name -> scene, got {_kind_of(scenes)}",
                         "give a mapping of name -> scene", source=str(params))
    for key in scenes:
        if not isinstance(key, str):
            raise SceneError(f"scenes.{key}", "scene names must be strings", "quote the name",
                             source=str(params))
    return scenes


def scene_names(params: str | os.PathLike = "params.yaml") -> list[str]:
    """The names of the scenes in ``params`` (file order)."""
    return list(_params_scenes(Path(params)))


# ---------------------------------------------------------------------- overrides


def _override_parts(text: str) -> tuple[str, list[str], Any]:
    if not isinstance(text, str) or "=" not in text:
        raise SceneError(f"--set {_show(text)}", "expected key.path=value",
                         "e.g. --set disk.E=96.5e9")
    key, _, raw_value = text.partition("=")
    key = key.strip()
    parts = key.split(".")
    if not key or any(not p for p in parts):
        raise SceneError(f"--set {_show(text)}", "empty key in the path", "e.g. --set disk.E=96.5e9")
    value = _parse_yaml(raw_value, f"--set {key}")
    return key, parts, value


def _set_in_list(container: Any, index_text: str, path: str, value: Any) -> None:
    if not isinstance(container, list):
        raise SceneError(path, f"cannot index {_kind_of(container)}",
                         "set the whole value instead, e.g. key=[1, 2, 3]")
    try:
        index = int(index_text)
    except ValueError:
        raise SceneError(path, f"{index_text!r} is not a list index",
                         f"use 0..{len(container) - 1}") from None
    if not -len(container) <= index < len(container):
        raise SceneError(path, f"index {index} out of range for a list of {len(container)}",
                         f"use 0..{len(container) - 1}, or set the whole list")
    container[index] = value


def _apply_override(data: dict, text: str) -> str:
    """Apply one ``key.path=value`` to ``data`` in place; return the key path."""
    key, parts, value = _override_parts(text)
    head = parts[0]
    where = f"--set {key}"
    if head not in _SCHEMA:
        raise SceneError(head, f"unknown key in {where}", _did_you_mean(head, tuple(_SCHEMA)))
    kind = _SCHEMA[head]
    if len(parts) == 1:
        data[head] = value
        return key
    if kind is None:                                   # a top-level value
        if head in _LIST_FIELDS and len(parts) == 2:
            _set_in_list(data.get(head), parts[1], key, value)
            return key
        raise SceneError(key, f"'{head}' is a value, not a section ({where})",
                         f"use --set {head}=...")
    section = data.get(head)
    if section is None:
        section = data[head] = {}
    if not isinstance(section, dict):
        raise SceneError(head, f"is {_kind_of(section)} in the scene, not a mapping ({where})",
                         f"set the whole section, e.g. --set {head}={{...}}")
    if kind is _FREE:                                  # analysis, audio: any path
        node = section
        for i, part in enumerate(parts[1:-1], start=1):
            child = node.get(part) if isinstance(node, dict) else None
            if isinstance(node, list):
                raise SceneError(".".join(parts[:i + 1]), f"cannot descend into a list ({where})",
                                 "set the whole list instead")
            if child is None:
                child = node[part] = {}
            if not isinstance(child, (dict, list)):
                raise SceneError(".".join(parts[:i + 1]),
                                 f"is {_kind_of(child)}, not a mapping ({where})",
                                 "set the whole value instead")
            node = child
        if isinstance(node, list):
            _set_in_list(node, parts[-1], key, value)
        else:
            node[parts[-1]] = value
        return key
    sub = parts[1]
    if sub not in kind:
        raise SceneError(f"{head}.{sub}", f"unknown key in {where}", _did_you_mean(sub, kind))
    if len(parts) == 2:
        section[sub] = value
        return key
    if f"{head}.{sub}" in _LIST_FIELDS and len(parts) == 3:
        _set_in_list(section.get(sub), parts[2], key, value)
        return key
    raise SceneError(key, f"'{head}.{sub}' has no sub-keys ({where})", f"use --set {head}.{sub}=...")


def _override_note(err_path: str, applied: list[tuple[str, str]]) -> str:
    """' (from --set ...)' when the failing field was set on the command line."""
    for key, text in applied:
        norm = ".".join(key.split(".")[:2])
        if err_path == norm or err_path.startswith(norm + ".") or err_path.startswith(norm + "["):
            return f" (from --set {text.strip()})"
    return ""


# --------------------------------------------------------------------------- load


def _looks_like_path(ref: str) -> bool:
    return ref.endswith((".yaml", ".yml", ".json")) or "/" in ref or os.sep in ref


def load_scene(ref: str | os.PathLike, *, params: str | os.PathLike = "params.yaml",
               overrides: Sequence[str] = ()) -> Scene:
    """Load and validate one scene.

    ``ref`` is a path to an existing YAML file holding one scene (its name is its
    ``name:`` key, else the file's stem), or the name of a scene in ``params``.
    ``overrides`` are ``key.path=value`` strings (value parsed as YAML) applied to the
    raw mapping before validation.
    """
    if isinstance(overrides, str):
        overrides = (overrides,)
    text = os.fspath(ref)
    path = Path(text)
    if path.is_file():
        source, prefix = str(path), ""
        data = _read_yaml(path)
        if not isinstance(data, Mapping):
            got = "an empty file" if data is None else _kind_of(data)
            raise SceneError(source, f"top level must be a mapping, got {got}",
                             "write the scene as a mapping with disk, dissipation, initial, t_end")
        given = data.get("name")
        name = given if isinstance(given, str) and given else path.stem
    elif path.is_dir():
        raise SceneError(text, "is a directory, not a scene file",
                         "pass a scene YAML file or a scene name")
    elif _looks_like_path(text):
        raise SceneError(text, "scene file not found", _yaml_files_near(path))
    else:
        params_path = Path(params)
        scenes = _params_scenes(params_path)
        if text not in scenes:
            names = list(scenes)
            guess = _suggest(text, names)
            fix = f"available scenes: {', '.join(names) if names else '(none)'}"
            if guess is not None:
                fix = f"did you mean '{guess}'? ({fix})"
            raise SceneError(f"scene {text!r}", f"not a file and not a scene in {params_path}", fix)
        source, prefix, name = str(params_path), f"scenes.{text}.", text
        data = scenes[text]
        if not isinstance(data, Mapping):
            raise SceneError(f"scenes.{text}", f"expected a mapping, got {_kind_of(data)}",
                             "give the scene as a mapping with disk, dissipation, initial, t_end",
                             source=source)

    data = copy.deepcopy(dict(data))
    applied = []
    for item in overrides:
        applied.append((_apply_override(data, item), item))
    try:
        return scene_from_dict(data, name=name)
    except SceneError as err:
        note = _override_note(err.path, applied) if err.problem is not None else ""
        if note:        # the culprit came from the command line, not from the file
            raise err._within(None, "", note) from None
        raise err._within(source, prefix) from None
