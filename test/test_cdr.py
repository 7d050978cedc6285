"""nodes/cdr.py: every prepared layout gives, byte for byte, what rclpy's own serializer makes of the same message
(frame ids of every length, so every alignment; joint lists of several sizes) but for the alignment padding, which
rclpy leaves unset (here zeros); it reads back through rclpy's deserializer; a byte that differs is caught."""

import math
import random

import pytest
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from aerostat_ros.nodes import cdr

FRAME_IDS = ["", "o", "od", "odo", "odom", "aerostat1/odom", "a/base_link", "x" * 9]


def values(rng, n):
    return [rng.uniform(-1e3, 1e3) for _ in range(n)]


def same_bytes(wire, msg):
    """The wire's bytes are rclpy's serialization of msg, padding aside (its gaps are zeros)."""
    ours, theirs = wire.data(), serialize_message(msg)
    if len(ours) != len(theirs):
        return False
    gaps = {i for start, end in wire.padding for i in range(start, end)}
    return (all(ours[i] == theirs[i] for i in range(len(ours)) if i not in gaps)
            and all(ours[i] == 0 for i in gaps))


def stamped(msg, sec, nanosec, frame_id):
    msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id = sec, nanosec, frame_id
    return msg


@pytest.mark.parametrize("frame_id", FRAME_IDS)
def test_odometry_bytes_are_rclpys(frame_id):
    rng = random.Random(len(frame_id))
    child = frame_id[::-1] + "_child"
    pose, pcov, twist, tcov = values(rng, 7), values(rng, 36), values(rng, 6), values(rng, 36)
    w = cdr.odometry(frame_id, child)
    w.set("stamp", 12, 345_678_901)
    w.set("pose", *pose)
    w.set("pose_covariance", *pcov)
    w.set("twist", *twist)
    w.set("twist_covariance", *tcov)
    m = stamped(Odometry(), 12, 345_678_901, frame_id)
    m.child_frame_id = child
    p = m.pose.pose
    p.position.x, p.position.y, p.position.z = pose[:3]
    p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = pose[3:]
    m.pose.covariance, m.twist.covariance = pcov, tcov
    t = m.twist.twist
    t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z = twist
    assert same_bytes(w, m)
    back = deserialize_message(w.data(), Odometry)
    assert back.child_frame_id == child and back.pose.pose.orientation.w == pose[6]
    assert list(back.twist.covariance) == tcov


@pytest.mark.parametrize("frame_id", FRAME_IDS)
def test_vector_and_wrench_bytes_are_rclpys(frame_id):
    rng = random.Random(7 + len(frame_id))
    v, wr = values(rng, 3), values(rng, 6)
    a, b = cdr.vector3_stamped(frame_id), cdr.wrench_stamped(frame_id)
    a.set("stamp", 3, 5)
    a.set("vector", *v)
    b.set("stamp", 2**31 - 1, 999_999_999)
    b.set("wrench", *wr)
    mv = stamped(Vector3Stamped(), 3, 5, frame_id)
    mv.vector.x, mv.vector.y, mv.vector.z = v
    mw = stamped(WrenchStamped(), 2**31 - 1, 999_999_999, frame_id)
    f, tq = mw.wrench.force, mw.wrench.torque
    f.x, f.y, f.z, tq.x, tq.y, tq.z = wr
    assert same_bytes(a, mv)
    assert same_bytes(b, mw)


@pytest.mark.parametrize("frame_id", FRAME_IDS[:5])
@pytest.mark.parametrize("names", [["a"], ["swing_x", "swing_y"], [f"thruster_{i}" for i in range(1, 5)],
                                   ["j", "jo", "joi"]])
@pytest.mark.parametrize("effort", [True, False])
def test_joint_state_bytes_are_rclpys(frame_id, names, effort):
    rng = random.Random(len(names))
    n = len(names)
    pos, vel, eff = values(rng, n), values(rng, n), values(rng, n)
    w = cdr.joint_state(frame_id, names, effort=effort)
    w.set("stamp", 1, 2)
    w.set("position", *pos)
    w.set("velocity", *vel)
    if effort:
        w.set("effort", *eff)
    m = stamped(JointState(), 1, 2, frame_id)
    m.name, m.position, m.velocity = list(names), pos, vel
    if effort:
        m.effort = eff
    assert same_bytes(w, m)


def test_clock_bytes_and_stamp_parts():
    w = cdr.clock()
    for t in (0.0, 0.005, 1.0, 12.345678901, 86400.9999999996, 2.0**30):
        sec, nanosec = cdr.stamp_parts(t)
        assert 0 <= nanosec < 1_000_000_000
        assert abs(sec + nanosec * 1e-9 - t) <= 1e-9 * max(1.0, t) * 1e-6 + 1e-9
        w.set("stamp", sec, nanosec)
        m = Clock()
        m.clock.sec, m.clock.nanosec = sec, nanosec
        assert same_bytes(w, m)


def test_a_time_just_below_a_whole_second_carries_into_it():
    """(t - sec) * 1e9 can round to 1e9: the nanoseconds carry into the seconds, never wrap back to the second
    before."""
    from aerostat_ros.nodes.topics import stamp_of

    assert cdr.stamp_parts(2.9999999999999996) == (3, 0)
    assert (stamp_of(0.99999999996).sec, stamp_of(0.99999999996).nanosec) == (1, 0)
    assert cdr.stamp_parts(2.9999999994) == (2, 999_999_999)


def test_a_wrong_value_or_layout_is_caught():
    """The comparison can fail: one value off, or a frame id laid out without its alignment."""
    w = cdr.vector3_stamped("odom")
    w.set("stamp", 1, 0)
    w.set("vector", 1.0, 2.0, 3.0)
    m = stamped(Vector3Stamped(), 1, 0, "odom")
    m.vector.x, m.vector.y, m.vector.z = 1.0, 2.0, math.nextafter(3.0, 4.0)
    assert not same_bytes(w, m)
    unaligned = cdr.Layout().stamp().string("od")
    unaligned.slots["vector"] = (cdr.struct.Struct("<3d"), len(unaligned.buf))   # no padding before the doubles
    unaligned.buf += bytes(24)
    u = unaligned.wire()
    u.set("stamp", 1, 0)
    u.set("vector", 1.0, 2.0, 3.0)
    m3 = stamped(Vector3Stamped(), 1, 0, "od")
    m3.vector.x, m3.vector.y, m3.vector.z = 1.0, 2.0, 3.0
    assert not same_bytes(u, m3)


@pytest.mark.parametrize("frame_id", FRAME_IDS)
@pytest.mark.parametrize("count", [0, 1, 2, 5])
def test_tf_message_bytes_are_rclpys(frame_id, count):
    from geometry_msgs.msg import TransformStamped
    from tf2_msgs.msg import TFMessage

    rng = random.Random(len(frame_id) + count)
    frames = [(f"{frame_id}{i}", f"child_{i}" * (i + 1)) for i in range(count)]
    w = cdr.tf_message(frames)
    m = TFMessage()
    for i, (parent, child) in enumerate(frames):
        tr = values(rng, 7)
        w.set(f"stamp{i}", i, 1000 * i)
        w.set(f"transform{i}", *tr)
        t = stamped(TransformStamped(), i, 1000 * i, parent)
        t.child_frame_id = child
        t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = tr[:3]
        r = t.transform.rotation
        r.x, r.y, r.z, r.w = tr[3:]
        m.transforms.append(t)
    assert same_bytes(w, m)
    back = deserialize_message(w.data(), TFMessage)
    assert [(t.header.frame_id, t.child_frame_id) for t in back.transforms] == frames
    if count:
        w.set("transform0", *([0.0] * 7))
        assert not same_bytes(w, m)                     # one value off: caught


@pytest.mark.parametrize("frame_id", FRAME_IDS)
def test_sensor_message_bytes_are_rclpys(frame_id):
    from geometry_msgs.msg import TwistWithCovarianceStamped
    from sensor_msgs.msg import FluidPressure, Imu, MagneticField, NavSatFix, Temperature

    rng = random.Random(7 + len(frame_id))
    q, qc, w, wc, a, ac = values(rng, 4), values(rng, 9), values(rng, 3), values(rng, 9), values(rng, 3), values(rng, 9)
    wire = cdr.imu(frame_id)
    wire.set("stamp", 3, 4)
    for name, v in (("orientation", q), ("orientation_covariance", qc), ("angular_velocity", w),
                    ("angular_velocity_covariance", wc), ("linear_acceleration", a),
                    ("linear_acceleration_covariance", ac)):
        wire.set(name, *v)
    m = stamped(Imu(), 3, 4, frame_id)
    m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w = q
    m.orientation_covariance, m.angular_velocity_covariance, m.linear_acceleration_covariance = qc, wc, ac
    m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = w
    m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z = a
    assert same_bytes(wire, m)

    fix, cov = values(rng, 3), values(rng, 9)
    wire = cdr.nav_sat_fix(frame_id)
    wire.set("stamp", 5, 6)
    wire.set("status", -1)
    wire.set("service", 13)
    wire.set("fix", *fix)
    wire.set("position_covariance", *cov)
    wire.set("position_covariance_type", 2)
    m = stamped(NavSatFix(), 5, 6, frame_id)
    m.status.status, m.status.service = -1, 13
    m.latitude, m.longitude, m.altitude = fix
    m.position_covariance, m.position_covariance_type = cov, 2
    assert same_bytes(wire, m)
    assert deserialize_message(wire.data(), NavSatFix).position_covariance_type == 2

    twist, tcov = values(rng, 6), values(rng, 36)
    wire = cdr.twist_with_covariance_stamped(frame_id)
    wire.set("stamp", 1, 2)
    wire.set("twist", *twist)
    wire.set("covariance", *tcov)
    m = stamped(TwistWithCovarianceStamped(), 1, 2, frame_id)
    t = m.twist.twist
    t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z = twist
    m.twist.covariance = tcov
    assert same_bytes(wire, m)

    for cls, field in ((FluidPressure, "fluid_pressure"), (Temperature, "temperature")):
        v = values(rng, 2)
        wire = cdr.scalar_stamped(frame_id)
        wire.set("stamp", 8, 9)
        wire.set("value", *v)
        m = stamped(cls(), 8, 9, frame_id)
        setattr(m, field, v[0])
        m.variance = v[1]
        assert same_bytes(wire, m)

    f, fc = values(rng, 3), values(rng, 9)
    wire = cdr.magnetic_field(frame_id)
    wire.set("stamp", 8, 9)
    wire.set("field", *f)
    wire.set("covariance", *fc)
    m = stamped(MagneticField(), 8, 9, frame_id)
    m.magnetic_field.x, m.magnetic_field.y, m.magnetic_field.z = f
    m.magnetic_field_covariance = fc
    assert same_bytes(wire, m)
    m.magnetic_field_covariance[4] += 1.0          # and a value that differs is caught
    assert not same_bytes(wire, m)
