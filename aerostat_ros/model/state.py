"""State layout and frames of the double-body model: the one place that names state, output and wrench
indices (a test fails on a bare index into these arrays anywhere else).

Frames inside the model follow the paper (docs/model.md §2):

* earth frame E: inertial, NED (x north, y east, z down); altitude h = -z_g;
* body frame B: origin at the hull centre (centre of buoyancy = main-body CG), FRD (x forward, y right,
  z down towards the suspension point at the bottom pole);
* Euler angles (phi, theta, psi): roll, pitch, yaw, ZYX sequence, R = Rz(psi) Ry(theta) Rx(phi) maps B to E.

The 16-element state (docs/model.md §3)::

    x = [x_g, y_g, z_g, phi, theta, psi, u, v, w, p, q, r, lx, ly, lx_dot, ly_dot]

* (x_g, y_g, z_g): hull-centre position in E, m;
* (phi, theta, psi): Euler angles, rad;
* (u, v, w): hull velocity in B, m/s;
* (p, q, r): hull angular rate in B, rad/s;
* (lx, ly): the first two components, in B, of the sling vector from the suspension point to the nacelle
  centre, m (lz = +sqrt(l^2 - lx^2 - ly^2) > 0: the nacelle hangs below);
* (lx_dot, ly_dot): their rates, m/s.

The ROS (ENU/FLU) and MAVLink views of these quantities are made in ``aerostat_ros.frames``, not here.
"""

STATE_SIZE = 16

# Indices, one per element (nothing else in the code base does index arithmetic on the state).
X_N, Y_E, Z_D = 0, 1, 2
PHI, THETA, PSI = 3, 4, 5
U, V, W = 6, 7, 8
P, Q, R = 9, 10, 11
LX, LY = 12, 13
LX_DOT, LY_DOT = 14, 15

# Groups, as slices.
POSITION = slice(0, 3)
EULER = slice(3, 6)
VELOCITY = slice(6, 9)
RATES = slice(9, 12)
SLING = slice(12, 14)
SLING_RATE = slice(14, 16)

STATE_NAMES = (
    "x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r", "lx", "ly", "lx_dot", "ly_dot",
)
STATE_UNITS = (
    "m", "m", "m", "rad", "rad", "rad", "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s", "m", "m", "m/s", "m/s",
)

# States on which the windless dynamics do not depend (position and heading: flat earth, constant
# density; with wind, V_w^B = R^T V_w^E depends on psi).  Linear analysis drops them.
IGNORABLE_STATES = (X_N, Y_E, Z_D, PSI)

# Longitudinal and lateral groups (used to name modes and to check the symmetry of the model).
LONGITUDINAL_STATES = (X_N, Z_D, THETA, U, W, Q, LX, LX_DOT)
LATERAL_STATES = (Y_E, PHI, PSI, V, P, R, LY, LY_DOT)

# Auxiliary outputs of one dynamics evaluation (filled by the kernel next to the state derivative).
AUX_TENSION = 0          # sling tension T, N (> 0 when taut)
AUX_LZ = 1               # lz, m
AUX_INCIDENCE = 2        # flow incidence alpha, rad
AUX_AIRSPEED = 3         # |V_a|, m/s
AUX_AERO_FX, AUX_AERO_FY, AUX_AERO_FZ = 4, 5, 6          # F_A in B, N
AUX_AERO_MX, AUX_AERO_MY, AUX_AERO_MZ = 7, 8, 9          # M_A steady + damping in B, N m (no Munk moment)
AUX_SLING_FX, AUX_SLING_FY, AUX_SLING_FZ = 10, 11, 12    # F_S, the sling's pull on the hull, in B, N
AUX_SLING_MX, AUX_SLING_MY, AUX_SLING_MZ = 13, 14, 15    # M_S = r_S x F_S in B, N m
AUX_AERO_FORCE = slice(AUX_AERO_FX, AUX_AERO_FZ + 1)
AUX_AERO_MOMENT = slice(AUX_AERO_MX, AUX_AERO_MZ + 1)
AUX_SLING_FORCE = slice(AUX_SLING_FX, AUX_SLING_FZ + 1)
AUX_SLING_MOMENT = slice(AUX_SLING_MX, AUX_SLING_MZ + 1)
AUX_SIZE = 16

AUX_NAMES = (
    "tension", "lz", "incidence", "airspeed",
    "aero_fx", "aero_fy", "aero_fz", "aero_mx", "aero_my", "aero_mz",
    "sling_fx", "sling_fy", "sling_fz", "sling_mx", "sling_my", "sling_mz",
)

# The body wrench input tau = [X, Y, Z, L, M, N] in B (FRD), N and N m.
WRENCH_SIZE = 6
WRENCH_NAMES = ("X", "Y", "Z", "L", "M", "N")
TAU_X, TAU_Y, TAU_Z, TAU_L, TAU_M, TAU_N = range(WRENCH_SIZE)
WRENCH_FORCE = slice(TAU_X, TAU_Z + 1)
WRENCH_MOMENT = slice(TAU_L, TAU_N + 1)


def zero_state():
    """The rest state: hull at the origin, level, nacelle straight below the suspension point."""
    import numpy as np

    return np.zeros(STATE_SIZE)


def make_state(**values):
    """A state vector from named elements, e.g. ``make_state(u=3.0)``; unnamed elements are zero."""
    import numpy as np

    x = np.zeros(STATE_SIZE)
    for name, value in values.items():
        try:
            x[STATE_NAMES.index(name)] = value
        except ValueError:
            raise KeyError(f"unknown state element {name!r}; known: {', '.join(STATE_NAMES)}") from None
    return x
