"""The scene schema: one frozen pydantic model per block, all SI.

A scene is :class:`Scene`: the disk (:class:`Disk`), its dissipation
(:class:`Dissipation`), how the run starts (one of :data:`InitialStart`, chosen by
``kind``), the treatment of sgn() (:class:`Friction`), the contact law (:class:`Contact`), the integrator
(:class:`Solver`), and the free-form ``analysis`` and ``audio`` settings the later
stages read. Each field's description is the fix shown when its value is wrong; each
default is written here once. The models are frozen pydantic dataclasses
(:func:`.types.block`): ``dataclasses.replace(scene, t_end=1.0)`` is a validated copy.
"""
from __future__ import annotations

import math
import re
import warnings
from typing import Annotated, Any, Literal, Union

from pydantic import Field, TypeAdapter, field_validator, model_validator

from ..integrate.rk import METHODS as SOLVER_METHODS
from ..physics.friction import DEFAULT_SLIP_WIDTH, DEFAULT_WIDTH as DEFAULT_SIGN_WIDTH, SIGN_LAWS
from ..physics.initial import rolling_velocity
from ..physics.modes import SHAPES
from ..physics.parameters import CONTACT_LAWS, MODELS
from .analyses import requested_analyses
from .errors import SceneError, invalid, show
from .signals import SIGNALS, SLIP_SIGNALS, missing_reads, requested_kinds, signals_of
from .types import Block, Free, NonNegative, Positive, Real, Whole, block, field, vector
from .walk import fields_of, tag

__all__ = [
    "CONTACT_LAWS", "DEFAULT_SIGN_WIDTH", "DEFAULT_SLIP_WIDTH", "INITIAL_KINDS", "MODELS", "SCENE_MODELS", "SIGN_LAWS", "THICK_DISK_RATIO",
    "AxisSpinStart", "Contact", "Disk", "Dissipation", "Friction", "Initial", "InitialStart", "Plate", "PseudosteadyStart",
    "Scene", "Solver", "Start", "StateStart",
]

THICK_DISK_RATIO = 0.1      # c/R above which the thin-plate model is questionable
#: What ``model:`` may say: ``auto`` (the project chooses: :mod:`pipeline.model_choice`) or one of
#: the kernels' models.
SCENE_MODELS = ("auto", *MODELS)
MIN_THICKNESS_RATIO = 1e-4  # c/R below which the plate is a membrane (and K_w underflows toward 0)
MAX_MOMENT_RATIO = 10.0     # d_i / (m g R) beyond which the disk stops within a fraction of a turn
MEMBER_SIGNAL = re.compile(r"q\d\d[cs]?(dot)?")  # a plate member's signal (pipeline.physics.modes.member_name)
SCENE_NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}")  # a folder name, never a path
MAX_B_RATIO = 100.0         # b / R beyond which no pseudosteady motion is a rolling disk's
Z1_TOLERANCE = 1e-9         # |z1 - R sin(theta)| allowed in a 'state' start, in units of R
VELOCITY_TOLERANCE = 1e-6   # rolling mismatch allowed in a 'state' start, in units of R max|rate|


def _choices(values) -> str:
    return ", ".join(repr(v) for v in values)


@block
class Disk(Block):
    """Material and geometry: E (Pa), rho (kg/m^3), nu (-), R (m), c (thickness, m)."""

    E: Real = field("give Young's modulus in Pa, e.g. 193e9", ge=1e3, le=1e16)  # above ~1e13: a numerically rigid disk
    rho: Real = field("give the density in kg/m^3, e.g. 7860", ge=1.0, le=1e5)
    nu: Real = field("give Poisson's ratio, strictly between -1 and 0.5, e.g. 0.30", gt=-1, lt=0.5)
    R: Real = field("give the disk radius in m, e.g. 0.5", ge=1e-4, le=100.0)
    c: Real = field("give the disk thickness in m, e.g. 0.01", gt=0)

    @model_validator(mode="after")
    def _plate(self) -> Disk:
        if not MIN_THICKNESS_RATIO * self.R <= self.c <= self.R:
            raise invalid(f"must be between {MIN_THICKNESS_RATIO:g} R and R ({MIN_THICKNESS_RATIO * self.R:.3g} to "
                          f"{self.R:g} m for R = {self.R:g} m), got {show(self.c)}",
                          fix="give the thickness of a plate, e.g. 0.02 R", path="c")
        return self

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


@block
class Dissipation(Block):
    """Dissipative moments d = (d1, d2, d3) in N m (Eq. 11), structural damping beta (kg/s), and the
    laws of real disks, each additive: rolling resistance, a lever arm delta (m; a moment delta Fz
    against the rolling rate), and the viscosity of the air layer under the disk (Pa s; Moffatt's
    law). ``docs/model.md`` derives both."""

    d: vector(3, NonNegative) = field("give three dissipative moments [d1, d2, d3] >= 0 in N m, e.g. [30, 3, 0]")
    beta: NonNegative = field("give the structural damping >= 0 in kg/s, e.g. 100")
    rolling_resistance: NonNegative = field("give the rolling-resistance lever arm >= 0 in m, at most R, e.g. 1e-6",
                                            0.0)
    air_viscosity: NonNegative = field("give the air's dynamic viscosity >= 0 in Pa s, e.g. 1.8e-5 (air at "
                                       "20 C), or 0 for none", 0.0, le=1.0, rule="in [0, 1]")


# ------------------------------------------------------------------------ the start


@block
class Start(Block):
    """How a run starts; :data:`InitialStart` is one of its kinds.

    A field that another kind uses reads as None (``state.theta_deg is None``).
    """

    kind: str

    def __getattr__(self, name: str) -> Any:
        if name in START_FIELDS:
            return None
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")


@block
class _Tilted(Start):
    """The fields of a start given by angles: the tilt, the contact point and phi, psi."""

    theta_deg: Real = field("give the initial tilt in degrees, from 0.001 to below 90, e.g. 20",
                            ge=1e-3, lt=90, rule="in [0.001, 90)")
    P: vector(2) = field("give the initial contact point on the floor as [x, y] in m, e.g. [1, 1]", (0.0, 0.0))
    phi_deg: Real = field("give the precession angle phi in degrees, e.g. 0", 0.0)
    psi_deg: Real = field("give the spin angle psi in degrees, e.g. 0", 0.0)
    slip: vector(2) = field("give the contact point's initial sliding velocity [vx, vy] in m/s (contact law "
                            "coulomb), e.g. [0, 0]", (0.0, 0.0))

    @field_validator("phi_deg", "psi_deg")
    @classmethod
    def _reduced(cls, angle: float) -> float:
        """phi and psi are cyclic: reduced to [0, 360) exactly (fmod is exact in floating point), so
        that 1e300 degrees is an angle, not a number whose sine has lost every digit."""
        return math.fmod(angle, 360.0) % 360.0


@block
class PseudosteadyStart(_Tilted):
    """The pseudosteady motion at tilt theta_deg with parameter b (m), contact point P (m)."""

    kind: Literal["pseudosteady"]
    b: Real = field("give the pseudosteady parameter b in m, e.g. 0", 0.0)


@block
class AxisSpinStart(_Tilted):
    """A spin omega (rad/s) about the axis from the contact point P to the centre."""

    kind: Literal["axis_spin"]
    omega: Real = field("give the non-zero spin rate about the axis from P to the centre in rad/s, e.g. -1.5")

    @field_validator("omega")
    @classmethod
    def _spins(cls, omega: float) -> float:
        if omega == 0.0:
            raise invalid(f"must be non-zero, got {show(omega)}")
        return omega


@block
class StateStart(Start):
    """A full state: q = (x1, y1, z1, phi, theta, psi, w1) and qdot, SI and radians."""

    kind: Literal["state"]
    q: vector(7) = field("give 7 numbers [x1, y1, z1, phi, theta, psi, w1] in m and rad")
    qdot: vector(7) = field("give 7 rates [x1', y1', z1', phi', theta', psi', w1'] in m/s and rad/s")

    @model_validator(mode="after")
    def _tilted(self) -> StateStart:
        theta = self.q[4]
        if not 0.0 < theta < math.pi / 2:
            raise invalid(f"theta must be in (0, pi/2) rad, got {show(theta)}",
                          fix="give the tilt in radians, e.g. 0.349 for 20 degrees", path="q[4]")
        return self


#: How a run starts: one of the kinds, chosen by its ``kind`` key.
InitialStart = Annotated[Union[PseudosteadyStart, AxisSpinStart, StateStart], Field(discriminator="kind")]
_START = TypeAdapter(InitialStart)
_KINDS = (PseudosteadyStart, AxisSpinStart, StateStart)
INITIAL_KINDS = tuple(tag(m, "kind") for m in _KINDS)
START_FIELDS = frozenset(name for m in _KINDS for name in fields_of(m))


def Initial(**fields: Any) -> Start:  # noqa: N802 -- stands for the union of the start kinds
    """The start of the kind ``fields["kind"]`` (a :class:`PseudosteadyStart`, ...), validated.

    Raises pydantic's ``ValidationError`` on bad fields.
    """
    return _START.validate_python(fields)


# ------------------------------------------------------------------------- the rest


@block
class Friction(Block):
    """Treatment of sgn() in Eq. (11): a law in SIGN_LAWS and its width (rad/s)."""

    sign: Literal[SIGN_LAWS] = field(f"give one of {_choices(SIGN_LAWS)}", "smooth")
    width: Positive = field(f"give the sgn() regularisation width in rad/s, from 1e-12 to 1e3, e.g. "
                            f"{DEFAULT_SIGN_WIDTH:g}", DEFAULT_SIGN_WIDTH, ge=1e-12, le=1e3,
                            rule="in [1e-12, 1e3]")


@block
class Contact(Block):
    """The contact law at P: ``rolling`` (the paper: P never slips) or ``coulomb`` (P slides once the
    reaction would leave the friction cone |F_t| <= mu Fz; the sliding force -mu_kinetic Fz s / |s|,
    mu_kinetic <= mu and mu by default, is regularised over a slip speed ``width``, m/s). ``stick``: ``exact`` holds a stuck P by the rolling
    constraint, with located switches into and out of sliding; ``smooth`` leaves it to the regularised
    law's stiff limit."""

    law: Literal[CONTACT_LAWS] = field(f"give one of {_choices(CONTACT_LAWS)}", "rolling")
    mu: Positive | None = field("give the contact's friction coefficient, in (0, 10], e.g. 0.3 for a coin on "
                                "wood (law coulomb needs it)", None, le=10.0, rule="in (0, 10]")
    width: Positive = field(f"give the slip-speed regularisation width in m/s, from 1e-12 to 1, e.g. "
                            f"{DEFAULT_SLIP_WIDTH:g}", DEFAULT_SLIP_WIDTH, ge=1e-12, le=1.0, rule="in [1e-12, 1]")
    stick: Literal["exact", "smooth"] = field("choose exact or smooth", "exact")
    mu_kinetic: Positive | None = field("give the sliding friction coefficient, in (0, mu], e.g. 0.25, or null "
                                        "for mu", None, rule="in (0, mu]")

    @model_validator(mode="after")
    def _coefficient(self) -> Contact:
        if self.law == "coulomb" and self.mu is None:
            raise invalid("is missing; law coulomb slides beyond mu Fz", fix="give mu, e.g. 0.3", path="mu")
        if self.law == "rolling" and (self.mu, self.mu_kinetic) != (None, None):
            key = "mu" if self.mu is not None else "mu_kinetic"
            raise invalid(f"is {show(getattr(self, key))}, but law rolling never slides", path=key,
                          fix="set law: coulomb to slide beyond mu Fz, or leave it out (null)")
        if self.mu_kinetic is not None and self.mu is not None and self.mu_kinetic != self.mu:
            if self.mu_kinetic > self.mu:
                raise invalid(f"is {show(self.mu_kinetic)}, above mu = {show(self.mu)}: a sliding contact grips "
                              "no more than a stuck one", fix=f"give mu_kinetic <= {show(self.mu)}, or null",
                              path="mu_kinetic")
            if self.stick == "smooth":
                raise invalid(f"is {show(self.mu_kinetic)}, but the smooth stick's regularised force tops out "
                              "at one coefficient", fix="set stick: exact, or leave mu_kinetic out (null)",
                              path="mu_kinetic")
        return self


#: Members (modal coordinates) a plate model may carry at most: each adds a stiff frequency.
MAX_PLATE_MEMBERS = 12


@block
class Plate(Block):
    """The plate model's modes (``model: plate``): a list of (nodal diameters n, nodal circles s),
    each bringing one member (n = 0) or its cos and sin members (n >= 1), and their ``shape``:
    ``free`` (Kirchhoff free-plate modes) or ``paper`` (the paper's f = 1 - r^2/R^2, mode (0, 1)
    only), and their structural damping: ``dissipation.beta`` (kg/s) on every member, or with a
    ``loss_factor`` eta, ``eta sqrt(K_k c_k)`` on member k (its free ring decays at eta omega_k / 2).
    :mod:`pipeline.physics.modes`."""

    modes: tuple[tuple[Whole, Whole], ...] = field("give a list of [n, s] pairs (nodal diameters, nodal circles), "
                                                   "e.g. [[0, 1], [2, 0]]", ((0, 1), (2, 0)))
    shape: Literal[SHAPES] = field(f"choose one of {_choices(SHAPES)}", "free")
    loss_factor: NonNegative | None = field("give a loss factor eta >= 0 (e.g. 0.002), or null to damp every member "
                                            "with dissipation.beta", None, le=1.0, rule="in [0, 1]")

    @model_validator(mode="after")
    def _elastic(self) -> Plate:
        if not self.modes:
            raise invalid("is empty", fix="give at least one mode, e.g. [[0, 1]]", path="modes")
        for i, (n, s) in enumerate(self.modes):
            if not 0 <= n <= 9 or not 0 <= s <= 9:
                raise invalid(f"[{n}, {s}] is beyond the modes offered", path=f"modes[{i}]",
                              fix="give n and s from 0 to 9")
            if n < 2 and s == 0:
                raise invalid(f"[{n}, {s}] is no elastic free-plate mode", path=f"modes[{i}]",
                              fix="give n >= 0 and s >= 0, s >= 1 for n = 0 or 1 ((0, 0) and (1, 0) are the rigid "
                                  "translation and rocking), e.g. [2, 0]")
            if self.shape == "paper" and (n, s) != (0, 1):
                raise invalid(f"[{n}, {s}] has no paper shape: the paper's f = 1 - r^2/R^2 is the mode (0, 1) only",
                              path=f"modes[{i}]", fix="give modes: [[0, 1]] with shape paper, or shape: free")
        if len(set(self.modes)) != len(self.modes):
            raise invalid(f"lists a mode twice: {[list(m) for m in self.modes]}", fix="list each mode once",
                          path="modes")
        members = sum(1 if n == 0 else 2 for n, _ in self.modes)
        if members > MAX_PLATE_MEMBERS:
            raise invalid(f"has {members} members (n >= 1 modes count twice), above {MAX_PLATE_MEMBERS}",
                          fix=f"give at most {MAX_PLATE_MEMBERS} members", path="modes")
        return self


@block
class Solver(Block):
    """Integrator settings: rtol, fs (Hz; None = chosen from the disk and model:
    :func:`pipeline.simulation.sample_rate`), stop angle (deg), step cap,
    the method (``auto``: DOP853, switching to Rodas5P where the motion is stiff), the cap on
    a run's working memory (MB; :func:`pipeline.simulation.disk_problem` refuses a run beyond it)
    the precision ``trajectory.npz`` stores the signals in (``float32`` halves the file; the
    integration and ``t`` are float64 either way, and the stages read the signals back as float64)
    and which signals it stores (``store``: names from :data:`pipeline.schema.signals.SIGNALS`, ``t``
    always; None: all; the scene refuses a list that lacks what its analyses or renders read)."""

    rtol: Real = field("give a relative tolerance in [1e-14, 1e-2] (float64 resolves no finer), e.g. 1e-10",
                       1e-10, ge=1e-14, le=1e-2, rule="in [1e-14, 1e-2]")
    fs: Positive | None = field("give the sample rate in Hz (> 0), or null to choose it from the disk and model", None)
    theta_min_deg: Real = field("give the stop angle in degrees, in [0, 90), e.g. 1", 1.0, ge=0, lt=90)
    max_steps: Whole = field("give a positive whole number of steps, e.g. 20000000", 20_000_000, gt=0,
                             rule="positive")
    method: Literal[tuple(SOLVER_METHODS)] = field("choose auto, dop853 or rodas5p", "auto")
    max_memory_mb: Positive = field("give the working memory a run may take, in MB, e.g. 4096", 4096.0)
    precision: Literal["float64", "float32"] = field("choose float64 or float32", "float64")
    store: tuple[str, ...] | None = field("give a list of signal names, e.g. [theta, phidot, psidot, Fz], or null "
                                          "for every signal", None)

    @field_validator("store")
    @classmethod
    def _known_signals(cls, store):
        if store is None:
            return store
        for i, name in enumerate(store):
            if name not in SIGNALS + SLIP_SIGNALS and not MEMBER_SIGNAL.fullmatch(name):
                raise invalid(f"unknown signal {name!r}", fix=f"give names from {list(SIGNALS + SLIP_SIGNALS)}, or a "
                              "plate member's (q20c, q20cdot, ...)", path=f"[{i}]")
        if len(set(store)) != len(store):
            raise invalid(f"a signal is listed twice in {list(store)}", fix="list each signal once")
        return store


@block
class Scene(Block):
    """One fully resolved, validated scene (all SI).

    ``analysis`` and ``audio`` are free-form plain data, kept for the later stages
    (which validate them: :func:`pipeline.schema.analyses.requested_analyses`,
    :class:`pipeline.audio.settings.Audio`).
    """

    name: str = field("give the scene's name as a string (it must match the scene's key)", min_length=1)

    @field_validator("name")
    @classmethod
    def _slug(cls, name: str) -> str:
        """A name is a folder's name (``data/<name>``, ``reports/<name>``): never a path."""
        if not SCENE_NAME.fullmatch(name):
            raise invalid(f"must be a plain name (letters, digits, '.', '_', '-'; not starting with '.'; "
                          f"at most 64 characters), got {show(name)}", fix="name the scene like 'steel_20deg'")
        return name
    model: Literal[SCENE_MODELS] = field(f"give one of {_choices(SCENE_MODELS)}", "auto")
    disk: Disk = field("give a mapping with E (Pa), rho (kg/m^3), nu, R (m), c (m)")
    g: Positive = field("give the gravitational acceleration in m/s^2, at most 1e3, e.g. 9.81", 9.81, le=1e3,
                        rule="in (0, 1e3]")
    dissipation: Dissipation = field("give a mapping with d: [d1, d2, d3] (N m) and beta (kg/s), optionally "
                                     "rolling_resistance (m) and air_viscosity (Pa s)")
    initial: InitialStart = field("give a mapping with kind (pseudosteady, axis_spin or state) "
                                  "and the fields it needs")
    t_end: Positive = field("give the simulated time in s, > 0, e.g. 16")
    friction: Friction = field("give a mapping with sign and width", Friction())
    contact: Contact = field("give a mapping with law (rolling or coulomb), and for coulomb mu and optionally width",
                             Contact())
    solver: Solver = field("give a mapping with rtol, fs, theta_min_deg, max_steps, method", Solver())
    plate: Plate = field("give a mapping with modes (a list of [n, s]) and shape (free or paper)", Plate())
    mu: vector(None, Positive) = field("give a list of friction coefficients > 0, e.g. [0.2, 0.3, 0.5]",
                                       (0.2, 0.3, 0.5))
    analysis: Free = field("give a mapping or a list of plain data (or leave it out)", None)
    audio: Free = field("give a mapping or a list of plain data (or leave it out)", None)

    @model_validator(mode="after")
    def _start_fits_the_disk(self) -> Scene:
        """The start must be possible on this disk: b above its bound, a state on the floor and rolling."""
        start, R = self.initial, self.disk.R
        scale = self.disk.mass * self.g * R
        for i, d in enumerate(self.dissipation.d):
            if d > MAX_MOMENT_RATIO * scale:
                raise invalid(f"must be at most {MAX_MOMENT_RATIO:g} m g R = {MAX_MOMENT_RATIO * scale:.4g} N m for this "
                              f"disk, got {show(d)}", fix="give a moment of the order of m g R or below",
                              path=f"dissipation.d[{i}]")
        if self.dissipation.rolling_resistance > R:
            raise invalid(f"must be at most R = {R:g} m (a lever arm inside the contact), got "
                          f"{show(self.dissipation.rolling_resistance)}", fix="give a lever arm well below R, "
                          "e.g. 1e-6 m for steel on glass", path="dissipation.rolling_resistance")
        if start.kind in ("pseudosteady", "axis_spin") and start.theta_deg < self.solver.theta_min_deg:
            raise invalid(f"is below the stop angle solver.theta_min_deg = {self.solver.theta_min_deg:g}, "
                          f"got {show(start.theta_deg)}", fix="start above the stop angle, or lower "
                          "solver.theta_min_deg", path="initial.theta_deg")
        if start.kind == "pseudosteady" and abs(start.b) > MAX_B_RATIO * R:
            raise invalid(f"must be at most {MAX_B_RATIO:g} R = {MAX_B_RATIO * R:g} m in size, got {show(start.b)}",
                          fix="give b of the order of R or below (e.g. 0)", path="initial.b")
        if start.kind == "pseudosteady":
            bound = -R * math.cos(math.radians(start.theta_deg)) / 6.0
            if not start.b > bound:
                raise invalid(f"must be > -R cos(theta)/6 = {bound:.6g} m (R = {R:g} m, theta_deg = "
                              f"{start.theta_deg:g}) for a pseudosteady start, got {show(start.b)}",
                              fix="raise b above that bound (e.g. 0)", path="initial.b")
        sliding = self.contact.law == "coulomb"
        if start.slip is not None and any(start.slip) and not sliding:
            raise invalid(f"is {list(start.slip)} m/s, but contact.law rolling never slips",
                          fix="set contact.law: coulomb (with mu), or leave the slip out", path="initial.slip")
        elif start.kind == "state":
            q, qdot = start.q, start.qdot
            z1 = R * math.sin(q[4])
            if abs(q[2] - z1) > Z1_TOLERANCE * R:
                raise invalid(f"z1 = {q[2]!r} m breaks the contact constraint z1 = R sin(theta)",
                              fix=f"set q[2] to {z1!r} (R = {R!r} m, theta = q[4] = {q[4]!r} rad)",
                              path="initial.q[2]")
            velocity = rolling_velocity(q[3], q[4], qdot[3:6], R)
            checked = (2,) if sliding else (0, 1, 2)  # under coulomb, the horizontal mismatch is the slip
            mismatch = max(abs(qdot[i] - velocity[i]) for i in checked)
            if mismatch > VELOCITY_TOLERANCE * (R * max(abs(r) for r in qdot[3:6]) + 1e-300):
                what = "z1' breaks the floor constraint" if sliding else "x1', y1', z1' break the rolling constraint"
                raise invalid(f"{what}: {list(qdot[:3])} m/s",
                              fix=f"set them to {[float(v) for v in velocity]} (r1' = rho x omega"
                                  f"{'; x1, y1 may add a slip' if sliding else ''})", path="initial.qdot[0:3]")
        return self

    @model_validator(mode="after")
    def _plate_model(self) -> Scene:
        """The plate model rolls (no Coulomb contact)."""
        if self.model == "plate" and self.contact.law != "rolling":
            raise invalid(f"is {self.contact.law!r}, but model plate rolls", path="contact.law",
                          fix="set contact.law: rolling, or model: flexible for Coulomb contact")
        return self

    @model_validator(mode="after")
    def _stores_what_is_read(self) -> Scene:
        """``solver.store`` holds what the scene's analyses and renders read, and no slip without sliding."""
        store = self.solver.store
        if store is None:
            return self
        every = signals_of(self.contact.law, self.plate.modes if self.model == "plate" else None)
        for i, name in enumerate(store):
            if name in SLIP_SIGNALS and name not in every:
                raise invalid(f"{name!r} is a sliding contact's signal, but contact.law rolling never slips",
                              fix=f"set contact.law: coulomb, or leave {name} out", path=f"solver.store[{i}]")
            if name not in every:
                raise invalid(f"{name!r} is no member of this scene's plate modes {[list(m) for m in self.plate.modes]}"
                              f"{'' if self.model == 'plate' else ' (model plate only)'}",
                              fix=f"give members of plate.modes, or leave {name} out", path=f"solver.store[{i}]")
        try:
            analyses = requested_analyses(self)
        except SceneError:  # a bad analysis list is refused by its own stage, in its own words
            return self
        modes = self.plate.modes if self.model == "plate" else None
        for section, name, lacking in missing_reads(store, analyses, requested_kinds(self.audio), modes):
            raise invalid(f"lacks {', '.join(lacking)}, which {section} {name} reads",
                          fix=f"add {', '.join(lacking)} to solver.store, or drop {name} from {section}",
                          path="solver.store")
        return self

    @model_validator(mode="after")
    def _thin(self) -> Scene:
        """Warn (UserWarning) for a thick disk, c/R > THICK_DISK_RATIO, unless it runs rigid (no bending)."""
        ratio = self.disk.c / self.disk.R
        if ratio > THICK_DISK_RATIO and self.model != "rigid":
            warnings.warn(f"scene {self.name!r}: disk.c: c/R = {ratio:.3g} > {THICK_DISK_RATIO:g} is a thick "
                          "disk; the thin-plate bending model (Eq. 7) may not hold", UserWarning, stacklevel=2)
        return self
