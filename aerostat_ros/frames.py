"""Frame conversions, in one place: the model's NED/FRD (as in the paper and MAVLink) and ROS's ENU/FLU.

* earth: NED (x north, y east, z down)  <->  ENU (x east, y north, z up):   p_enu = (p_e, p_n, -p_d)
* body:  FRD (x forward, y right, z down) <-> FLU (x forward, y left, z up): v_flu = (v_x, -v_y, -v_z)
* attitude: q_enu<-flu = q_ENU<-NED * q_ned<-frd * q_FRD<-FLU (the mavros convention);
  yaw_enu = pi/2 - psi_ned.

Quaternions are (w, x, y, z) tuples/arrays here, Hamilton convention, rotating vectors from the child frame
to the parent frame.
"""

import math

import numpy as np

_S = math.sqrt(0.5)
Q_ENU_FROM_NED = np.array([0.0, _S, _S, 0.0])     # (w, x, y, z)
Q_FRD_FROM_FLU = np.array([0.0, 1.0, 0.0, 0.0])


def ned_to_enu(v):
    v = np.asarray(v, dtype=float)
    return np.array([v[1], v[0], -v[2]])


enu_to_ned = ned_to_enu  # the map is its own inverse


def frd_to_flu(v):
    v = np.asarray(v, dtype=float)
    return np.array([v[0], -v[1], -v[2]])


flu_to_frd = frd_to_flu


def quat_multiply(a, b):
    aw, ax, ay, az = np.asarray(a, dtype=float).tolist()      # Python floats: numpy scalars cost ~10x the arithmetic
    bw, bx, by, bz = np.asarray(b, dtype=float).tolist()
    return np.array([
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ])


def quat_conjugate(q):
    return np.array([q[0], -q[1], -q[2], -q[3]])


def quat_from_euler_zyx(roll, pitch, yaw):
    """q for R = Rz(yaw) Ry(pitch) Rx(roll) (child -> parent)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return np.array([
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ])


def euler_zyx_from_quat(q):
    """(roll, pitch, yaw) of a unit quaternion, the inverse of quat_from_euler_zyx."""
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def quat_to_matrix(q):
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def q_enu_flu_from_ned_frd(q_ned_frd):
    q = quat_multiply(quat_multiply(Q_ENU_FROM_NED, q_ned_frd), Q_FRD_FROM_FLU)
    return q if q[0] >= 0 else -q


def q_ned_frd_from_enu_flu(q_enu_flu):
    q = quat_multiply(quat_multiply(quat_conjugate(Q_ENU_FROM_NED), q_enu_flu), quat_conjugate(Q_FRD_FROM_FLU))
    return q if q[0] >= 0 else -q


def attitude_enu_flu(phi, theta, psi):
    """ROS orientation (base_link FLU -> odom ENU) from the model's Euler angles (FRD -> NED)."""
    return q_enu_flu_from_ned_frd(quat_from_euler_zyx(phi, theta, psi))


def wrench_frd_to_flu(wrench):
    """[X, Y, Z, L, M, N] FRD -> (force FLU, torque FLU)."""
    w = np.asarray(wrench, dtype=float)
    return frd_to_flu(w[:3]), frd_to_flu(w[3:6])


def wrench_flu_to_frd(force_flu, torque_flu):
    return np.concatenate([flu_to_frd(force_flu), flu_to_frd(torque_flu)])


def nacelle_swing_angles(lx, ly, lx_dot, ly_dot, sling_length_m):
    """Swing angles (g1, g2) and rates of docs/model.md §10.5: l = l (sin g1 cos g2, -sin g2, cos g1 cos g2) in FRD.

    g1 > 0: nacelle forward of the suspension point; g2 > 0: nacelle to the left (FRD -y)."""
    l = sling_length_m
    lz = math.sqrt(max(l * l - lx * lx - ly * ly, 0.0))
    lz_dot = -(lx * lx_dot + ly * ly_dot) / lz if lz > 0 else 0.0
    g1 = math.atan2(lx, lz)
    g2 = math.asin(max(-1.0, min(1.0, -ly / l)))
    rho2 = lx * lx + lz * lz
    g1_dot = (lx_dot * lz - lx * lz_dot) / rho2 if rho2 > 0 else 0.0
    g2_dot = -ly_dot / (l * math.cos(g2)) if math.cos(g2) > 0 else 0.0
    return (g1, g2), (g1_dot, g2_dot)


def sling_from_swing_angles(g1, g2, g1_dot, g2_dot, sling_length_m):
    """(lx, ly, lx_dot, ly_dot) from the swing angles and rates: the inverse of nacelle_swing_angles."""
    l = sling_length_m
    lx = l * math.sin(g1) * math.cos(g2)
    ly = -l * math.sin(g2)
    lx_dot = l * (math.cos(g1) * math.cos(g2) * g1_dot - math.sin(g1) * math.sin(g2) * g2_dot)
    ly_dot = -l * math.cos(g2) * g2_dot
    return lx, ly, lx_dot, ly_dot


WGS84_A_M = 6_378_137.0                       # semi-major axis
WGS84_F = 1.0 / 298.257223563                 # flattening
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)          # first eccentricity squared


def geodetic_to_ecef(lat_deg, lon_deg, alt_m):
    """WGS-84: X = (N + h) cos(lat) cos(lon), Y = (N + h) cos(lat) sin(lon), Z = (N (1 - e^2) + h) sin(lat),
    N = a / sqrt(1 - e^2 sin^2(lat))."""
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    n = WGS84_A_M / math.sqrt(1.0 - WGS84_E2 * math.sin(lat) ** 2)
    return ((n + alt_m) * math.cos(lat) * math.cos(lon), (n + alt_m) * math.cos(lat) * math.sin(lon),
            (n * (1.0 - WGS84_E2) + alt_m) * math.sin(lat))


def ecef_to_geodetic(x, y, z):
    """(lat deg, lon deg, h m) of an ECEF point, WGS-84, by fixed-point iteration on the latitude
    (tan(lat) = z / (p (1 - e^2 N / (N + h)))), h = p cos(lat) + z sin(lat) - a^2 / N (stable at the poles)."""
    p = math.hypot(x, y)
    lat = math.atan2(z, p * (1.0 - WGS84_E2))
    for _ in range(6):                        # converges to well under a millimetre near the Earth
        n = WGS84_A_M / math.sqrt(1.0 - WGS84_E2 * math.sin(lat) ** 2)
        h = p * math.cos(lat) + z * math.sin(lat) - WGS84_A_M ** 2 / n
        lat = math.atan2(z, p * (1.0 - WGS84_E2 * n / (n + h)))
    n = WGS84_A_M / math.sqrt(1.0 - WGS84_E2 * math.sin(lat) ** 2)
    h = p * math.cos(lat) + z * math.sin(lat) - WGS84_A_M ** 2 / n
    return math.degrees(lat), math.degrees(math.atan2(y, x)), h


def ned_to_geodetic(ned_m, home_lat_deg, home_lon_deg, home_alt_m):
    """(lat deg, lon deg, alt m) of a point given in the local NED frame whose origin is the home position
    (WGS-84): the NED offset turned into ECEF at home, added to home's ECEF position, back to geodetic."""
    n, e, d = (float(c) for c in ned_m)
    lat, lon = math.radians(home_lat_deg), math.radians(home_lon_deg)
    sl, cl, so, co = math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)
    x0, y0, z0 = geodetic_to_ecef(home_lat_deg, home_lon_deg, home_alt_m)
    return ecef_to_geodetic(x0 - sl * co * n - so * e - cl * co * d,
                            y0 - sl * so * n + co * e - cl * so * d,
                            z0 + cl * n - sl * d)


def odometry_to_ned(position_enu, orientation_wxyz_enu_flu, linear_flu, angular_flu):
    """From ROS odometry (ENU pose, FLU twist) to the MAVLink/paper frames: (position NED, q NED<-FRD (w, x, y,
    z), velocity NED, body velocity FRD, body rates FRD)."""
    pos_ned = enu_to_ned(position_enu)
    q_ned_frd = q_ned_frd_from_enu_flu(np.asarray(orientation_wxyz_enu_flu, dtype=float))
    vel_frd = flu_to_frd(linear_flu)
    rates_frd = flu_to_frd(angular_flu)
    vel_ned = quat_to_matrix(q_ned_frd) @ vel_frd
    return pos_ned, q_ned_frd, vel_ned, vel_frd, rates_frd


def geodetic_to_ned(lat_deg, lon_deg, alt_m, home_lat_deg, home_lon_deg, home_alt_m):
    """The local NED position (m) of a geodetic point (WGS-84), in the frame whose origin is the home position;
    the inverse of ned_to_geodetic: the ECEF offset from home rotated into home's NED axes."""
    lat, lon = math.radians(home_lat_deg), math.radians(home_lon_deg)
    sl, cl, so, co = math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)
    x, y, z = geodetic_to_ecef(lat_deg, lon_deg, alt_m)
    x0, y0, z0 = geodetic_to_ecef(home_lat_deg, home_lon_deg, home_alt_m)
    dx, dy, dz = x - x0, y - y0, z - z0
    return np.array([-sl * co * dx - sl * so * dy + cl * dz,
                     -so * dx + co * dy,
                     -cl * co * dx - cl * so * dy - sl * dz])


_NED_TO_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
_FRD_TO_FLU = np.diag([1.0, -1.0, -1.0])


def covariance_ned_to_enu(c):
    """A 3x3 covariance of an earth-frame vector, NED -> ENU: T C T^T."""
    return _NED_TO_ENU @ np.asarray(c, dtype=float) @ _NED_TO_ENU.T


def covariance_frd_to_flu(c):
    """A 3x3 covariance of a body-frame vector, FRD -> FLU."""
    return _FRD_TO_FLU @ np.asarray(c, dtype=float) @ _FRD_TO_FLU
