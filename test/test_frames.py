"""Frame conversions (NED/FRD <-> ENU/FLU), both ways, against rotation matrices."""

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from aerostat_ros import frames
from aerostat_ros.model.dynamics import rotation_body_to_earth
from aerostat_ros.model.geometry import wrap_pi_array

angles = st.floats(-1.4, 1.4)


@settings(max_examples=100, deadline=None)
@given(angles, angles, st.floats(-math.pi, math.pi))
@example(0.0, 0.0, math.pi)                    # a half turn: w = 0
@example(0.9375, 1.4, -3.1415926535897927)     # a heading of -pi comes back as +pi: the same angle
def test_quaternion_matches_the_model_rotation_and_round_trips(phi, theta, psi):
    q = frames.quat_from_euler_zyx(phi, theta, psi)
    assert np.allclose(frames.quat_to_matrix(q), rotation_body_to_earth(phi, theta, psi), atol=1e-12)
    # the angles back, each up to a whole turn
    assert np.allclose(wrap_pi_array(np.subtract(frames.euler_zyx_from_quat(q), (phi, theta, psi))), 0.0, atol=1e-9)
    q_ros = frames.attitude_enu_flu(phi, theta, psi)
    # a body vector seen in ENU two ways: rotate in NED then convert, or convert then rotate in ENU
    v_frd = np.array([0.3, -1.2, 2.0])
    via_ned = frames.ned_to_enu(rotation_body_to_earth(phi, theta, psi) @ v_frd)
    via_enu = frames.quat_to_matrix(q_ros) @ frames.frd_to_flu(v_frd)
    assert np.allclose(via_ned, via_enu, atol=1e-12)
    back = frames.q_ned_frd_from_enu_flu(q_ros)
    # the same rotation; q and -q are one rotation, and with w = 0 (a half turn) either sign may come back
    assert min(np.abs(back - q).max(), np.abs(back + q).max()) < 1e-12
    assert back[0] >= -1e-12


def test_known_headings():
    # facing north in NED (psi = 0) is yaw pi/2 in ENU; facing east (psi = pi/2) is yaw 0
    for psi, yaw_enu in ((0.0, math.pi / 2), (math.pi / 2, 0.0)):
        roll, pitch, yaw = frames.euler_zyx_from_quat(frames.attitude_enu_flu(0.0, 0.0, psi))
        assert (roll, pitch) == pytest.approx((0.0, 0.0), abs=1e-12)
        assert yaw == pytest.approx(yaw_enu, abs=1e-12)
    # nose up in FRD (theta > 0) stays nose up in FLU: ROS pitch is -theta about the FLU y (left) axis
    _, pitch, _ = frames.euler_zyx_from_quat(frames.attitude_enu_flu(0.0, 0.2, 0.0))
    assert pitch == pytest.approx(-0.2, abs=1e-12)


def test_vector_maps_are_involutions():
    v = np.array([1.0, 2.0, 3.0])
    assert np.allclose(frames.ned_to_enu(v), [2, 1, -3])
    assert np.allclose(frames.enu_to_ned(frames.ned_to_enu(v)), v)
    assert np.allclose(frames.frd_to_flu(v), [1, -2, -3])
    f, t = frames.wrench_frd_to_flu([1, 2, 3, 4, 5, 6])
    assert np.allclose(frames.wrench_flu_to_frd(f, t), [1, 2, 3, 4, 5, 6])


def test_swing_angles_rebuild_the_sling_vector():
    l = 2.0
    lx, ly, lxd, lyd = 0.3, -0.4, 0.05, 0.02
    (g1, g2), (g1d, g2d) = frames.nacelle_swing_angles(lx, ly, lxd, lyd, l)
    rebuilt = l * np.array([math.sin(g1) * math.cos(g2), -math.sin(g2), math.cos(g1) * math.cos(g2)])
    assert np.allclose(rebuilt[:2], [lx, ly], atol=1e-12)
    h = 1e-6
    (a1, a2), _ = frames.nacelle_swing_angles(lx + h * lxd, ly + h * lyd, lxd, lyd, l)
    assert (a1 - g1) / h == pytest.approx(g1d, rel=1e-4)
    assert (a2 - g2) / h == pytest.approx(g2d, rel=1e-4)


@settings(max_examples=200, deadline=None)
@given(st.floats(-89.9, 89.9), st.floats(-180.0, 180.0), st.floats(-500.0, 60_000.0),
       st.lists(st.floats(-1e5, 1e5), min_size=3, max_size=3))
@example(90.0, 0.0, 0.0, [0.0, 0.0, -10.0])                  # the pole
def test_the_closed_form_geodetic_conversion_is_pymap3ds(lat, lon, alt, ned):
    import pymap3d

    got = frames.ned_to_geodetic(ned, lat, lon, alt)
    ref = pymap3d.ned2geodetic(*ned, lat, lon, alt)
    assert got[0] == pytest.approx(float(ref[0]), abs=1e-9) and got[2] == pytest.approx(float(ref[2]), abs=1e-3)
    assert abs((got[1] - float(ref[1]) + 180.0) % 360.0 - 180.0) < 1e-9 or abs(lat) > 89.99
    back = frames.geodetic_to_ned(*got, lat, lon, alt)       # and pymap3d's inverse takes it back
    assert np.allclose(back, ned, atol=1e-3)
    assert not np.allclose(frames.ned_to_geodetic(np.add(ned, [1.0, 0.0, 0.0]), lat, lon, alt)[:1], got[:1],
                           atol=1e-9, rtol=0)              # a metre north moves the latitude
