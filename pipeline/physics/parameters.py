"""Layout of the float64 parameter vector the compiled kernels read.

The kernels take one array ``p`` (numba-friendly, cacheable) instead of objects;
these indices name its entries. :func:`pipeline.physics.parameter_vector` fills it
from a scene.
"""
MASS = 0          # m = rho c pi R^2, kg
RADIUS = 1        # R, m
GRAVITY = 2       # g, m/s^2
STIFFNESS = 3     # K_w = 2 pi E c^3 / (3 (1 - nu) R^2), N/m
DAMPING = 4       # beta, kg/s
D1 = 5            # d1, N m (about a1, multiplies sgn(theta'))
D2 = 6            # d2, N m (about a2)
D3 = 7            # d3, N m (about a3 = e_z)
SIGN_WIDTH = 8    # regularisation width of sgn(), rad/s
THETA_MIN = 9     # stop threshold on theta, rad
MODEL = 10        # fidelity code, see MODELS
SIGN_LAW = 11     # treatment of sgn() in Eq. (11): see friction.SIGN_LAWS
SLIP1, SLIP2, SLIP3 = 12, 13, 14  # exact law: the sign of each slipping term (+-1), set per segment
STICK1 = 15       # exact law: 1 while theta' sticks at 0 (d1 holds it), else 0
KNEE = 16         # c of theta''s knee coordinate, rad/s (0: the integrator carries theta'; see coordinates)
ROLLING = 17      # delta, rolling-resistance lever arm, m (a moment delta Fz against the rolling rate)
AIR = 18          # mu_air, viscosity of the air layer under the disk, Pa s (Moffatt's law)
CONTACT = 19      # contact law code, see CONTACT_LAWS
MU = 20           # Coulomb friction coefficient of the contact (the coulomb law): static, the cone of the stick
SLIP_WIDTH = 21   # regularisation width of the slip direction, m/s (the coulomb law)
EXACT_STICK = 22  # the coulomb law: 1 if P sticks by the rolling constraint (located switches), 0 if by the
                  # regularised law's stiff limit
STUCK = 23        # exact stick: 1 while P sticks (the rolling law holds it), set per segment
PASSING = 24      # exact stick: 1 while a sliding slip passes through the knee without sticking, set per segment
MU_KINETIC = 25   # the coulomb law's coefficient while P slides (at most MU; MU itself by default)
MEMBERS = 26      # the plate model: how many modal coordinates (members) follow; 0 for the other models
N_PARAMS = 27
#: The plate model's members, from index N_PARAMS on, MEMBER_FIELDS entries each (SI): nodal
#: diameters n, TRIG (0: f = W cos(n gamma) on the rim, 1: W sin(n gamma)), the rim amplitude W
#: (1 for the free modes, 0 for the paper's shape), the first moment a = rho c int f dA (kg), the
#: modal mass c = rho c int f^2 dA (kg), stiffness K (N/m), damping beta (kg/s) and nodal circles s
#: (:func:`pipeline.physics.modes.plate_members`).
NODAL_DIAMETERS, TRIG, RIM, FIRST_MOMENT, MODAL_MASS, MODAL_STIFFNESS, MODAL_DAMPING, NODAL_CIRCLES = range(8)
MEMBER_FIELDS = 8

#: Contact laws, by code: ``rolling`` (the paper: P never slips, the horizontal reaction is a
#: multiplier) and ``coulomb`` (P slides once the reaction leaves the friction cone; the slip
#: velocity is a state and the horizontal reaction -mu Fz s / |s|, regularised over SLIP_WIDTH).
CONTACT_LAWS = ("rolling", "coulomb")
ROLLING_CONTACT, COULOMB = range(2)

#: Fidelity levels, by code: ``flexible`` integrates all seven coordinates; ``plate`` the rigid
#: motion with a list of plate modes (:mod:`pipeline.physics.plate`); ``quasistatic``
#: and ``rigid`` integrate the rigid disk (w1 = w1' = 0 in the dynamics, no stiff bending mode
#: to resolve); ``quasistatic`` then reports w1 at its static equilibrium under the contact
#: force (:func:`pipeline.physics.dynamics.quasistatic_bending`), ``rigid`` reports w1 = 0.
MODELS = ("flexible", "quasistatic", "rigid", "plate")
FLEXIBLE, QUASISTATIC, RIGID, PLATE = range(4)

# State vector y: rigid angles, bending mode, their rates, and the work dissipated so far; under
# Coulomb contact (only) two more, the velocity of the material point at P (the slip, m/s, floor frame).
# x1, y1 are integrated; z1 = R sin(theta) is not. The integrator carries theta' in slot
# THETADOT as its knee coordinate (pipeline.physics.coordinates; theta' itself when KNEE = 0).
X1, Y1, PHI, THETA, PSI, W1, PHIDOT, THETADOT, PSIDOT, W1DOT, DISSIPATED, SLIP_X, SLIP_Y = range(13)
N_STATE = 11            # the rolling contact's state
# The plate model's members: the first in W1, W1DOT; member k >= 1 at N_STATE + 2 (k - 1) and its rate after it.
N_SLIDING_STATE = 13    # Coulomb contact's
