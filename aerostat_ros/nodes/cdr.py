"""The sim's high-rate messages as serialized bytes, laid out once: for each publisher a buffer in the wire format
rclpy would produce (CDR, little endian, behind its 4-byte encapsulation header), with the constant parts (frame
ids, joint names, sizes) written at construction and the offsets of the parts that change kept by name.  Each frame
then writes its numbers in place (``struct.pack_into``) and ``Publisher.publish`` takes the bytes as they are.

Why: filling an rclpy message and converting it for the middleware costs 3-10 us a message, most of a publish when
the sim runs as fast as it can; writing the numbers into a prepared buffer costs about 1 us.  Subscribers see the
same message either way (test_cdr compares every layout with rclpy's own serializer, byte for byte but for the
alignment padding, which rclpy leaves unset and this writes as zeros).

CDR in brief: primitives are aligned to their size, counted from the end of the encapsulation header; a string is a
uint32 length (with its terminating NUL) and its bytes; a sequence a uint32 count and its elements; a fixed array
just its elements.  ``stamp_ns`` reads the leading stamp back (the recorder's time for a message).  No ROS import
here.
"""

from __future__ import annotations

import struct

ENCAPSULATION_CDR_LE = b"\x00\x01\x00\x00"
_U32 = struct.Struct("<I")
STAMP = struct.Struct("<iI")          # builtin_interfaces/Time: int32 sec, uint32 nanosec


def stamp_parts(t_s: float) -> tuple:
    """(sec, nanosec) of a builtin_interfaces/Time for a time in seconds (t >= 0)."""
    sec = int(t_s // 1)
    nanosec = int(round((t_s - sec) * 1e9))
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return sec, nanosec


def stamp_ns(data: bytes):
    """The leading Time of a serialized message (a std_msgs/Header's stamp, rosgraph_msgs/Clock's clock), ns; None
    when the data is too short, big-endian or the time negative."""
    start = len(ENCAPSULATION_CDR_LE)
    if len(data) < start + STAMP.size or data[1] != ENCAPSULATION_CDR_LE[1]:
        return None
    sec, nanosec = STAMP.unpack_from(data, start)
    return sec * 1_000_000_000 + nanosec if sec >= 0 else None


class Layout:
    """Builds a message's bytes field by field; ``field`` reserves a named, aligned slot for values that change."""

    def __init__(self):
        self.buf = bytearray(ENCAPSULATION_CDR_LE)
        self.slots = {}
        self.padding = []             # (start, end) of each alignment gap: zeros here (rclpy leaves them unset)

    def _align(self, size: int):
        gap = -(len(self.buf) - len(ENCAPSULATION_CDR_LE)) % size
        if gap:
            self.padding.append((len(self.buf), len(self.buf) + gap))
            self.buf += bytes(gap)

    def field(self, name: str, fmt: str, align: int) -> "Layout":
        """A slot of struct format ``fmt`` (little endian, one primitive type) aligned to ``align`` bytes."""
        self._align(align)
        packer = struct.Struct("<" + fmt)
        self.slots[name] = (packer, len(self.buf))
        self.buf += bytes(packer.size)
        return self

    def stamp(self, name: str = "stamp") -> "Layout":
        return self.field(name, STAMP.format[1:], 4)

    def string(self, text: str) -> "Layout":
        data = text.encode()
        self._align(4)
        self.buf += _U32.pack(len(data) + 1) + data + b"\x00"
        return self

    def count(self, n: int) -> "Layout":
        """A sequence's element count (constant): its elements follow."""
        self._align(4)
        self.buf += _U32.pack(n)
        return self

    def strings(self, texts) -> "Layout":
        """A sequence of strings (constant)."""
        self.count(len(texts))
        for text in texts:
            self.string(text)
        return self

    def doubles(self, name: str, n: int) -> "Layout":
        """A sequence of n float64 (its count constant, its values a slot)."""
        self._align(4)
        self.buf += _U32.pack(n)
        if not n:
            self._align(8)                                      # as rmw's serializer does, even for no element
            return self
        return self.field(name, f"{n}d", 8)

    def wire(self) -> "Wire":
        return Wire(self.buf, self.slots, self.padding)


class Wire:
    """One publisher's message bytes: ``set(name, *values)`` writes a slot, ``data()`` is what publish takes."""

    def __init__(self, buf: bytearray, slots: dict, padding=()):
        self.buf = buf
        self.slots = slots
        self.padding = list(padding)

    def set(self, name: str, *values):
        packer, offset = self.slots[name]
        packer.pack_into(self.buf, offset, *values)

    def data(self) -> bytes:
        return bytes(self.buf)


def header(layout: Layout, frame_id: str) -> Layout:
    """std_msgs/Header: the stamp slot and the frame id."""
    return layout.stamp().string(frame_id)


def odometry(frame_id: str, child_frame_id: str) -> Wire:
    """nav_msgs/Odometry: slots stamp, pose (x y z, quaternion x y z w), pose_covariance (36), twist (linear,
    angular), twist_covariance (36)."""
    lay = header(Layout(), frame_id).string(child_frame_id)
    return (lay.field("pose", "7d", 8).field("pose_covariance", "36d", 8)
            .field("twist", "6d", 8).field("twist_covariance", "36d", 8).wire())


def vector3_stamped(frame_id: str) -> Wire:
    """geometry_msgs/Vector3Stamped: slots stamp, vector (x y z)."""
    return header(Layout(), frame_id).field("vector", "3d", 8).wire()


def wrench_stamped(frame_id: str) -> Wire:
    """geometry_msgs/WrenchStamped: slots stamp, wrench (force x y z, torque x y z)."""
    return header(Layout(), frame_id).field("wrench", "6d", 8).wire()


def joint_state(frame_id: str, names, position: bool = True, velocity: bool = True, effort: bool = True) -> Wire:
    """sensor_msgs/JointState for fixed joints: slots stamp, position, velocity, effort (one value per joint each;
    a sequence left out is sent empty)."""
    n = len(names)
    lay = header(Layout(), frame_id).strings(list(names))
    for name, used in (("position", position), ("velocity", velocity), ("effort", effort)):
        lay.doubles(name, n if used else 0)
    return lay.wire()


def tf_message(frames) -> Wire:
    """tf2_msgs/TFMessage of fixed (parent, child) frame pairs: slots stamp0, transform0 (translation x y z,
    rotation x y z w), stamp1, transform1, ..."""
    lay = Layout().count(len(frames))
    for i, (parent, child) in enumerate(frames):
        lay.stamp(f"stamp{i}").string(parent).string(child).field(f"transform{i}", "7d", 8)
    return lay.wire()


def imu(frame_id: str) -> Wire:
    """sensor_msgs/Imu: slots stamp, orientation (x y z w), orientation_covariance (9), angular_velocity,
    angular_velocity_covariance (9), linear_acceleration, linear_acceleration_covariance (9)."""
    return (header(Layout(), frame_id).field("orientation", "4d", 8).field("orientation_covariance", "9d", 8)
            .field("angular_velocity", "3d", 8).field("angular_velocity_covariance", "9d", 8)
            .field("linear_acceleration", "3d", 8).field("linear_acceleration_covariance", "9d", 8).wire())


def nav_sat_fix(frame_id: str) -> Wire:
    """sensor_msgs/NavSatFix: slots stamp, status (int8), service (uint16), fix (latitude, longitude, altitude),
    position_covariance (9), position_covariance_type (uint8)."""
    return (header(Layout(), frame_id).field("status", "b", 1).field("service", "H", 2).field("fix", "3d", 8)
            .field("position_covariance", "9d", 8).field("position_covariance_type", "B", 1).wire())


def twist_with_covariance_stamped(frame_id: str) -> Wire:
    """geometry_msgs/TwistWithCovarianceStamped: slots stamp, twist (linear, angular), covariance (36)."""
    return header(Layout(), frame_id).field("twist", "6d", 8).field("covariance", "36d", 8).wire()


def scalar_stamped(frame_id: str) -> Wire:
    """sensor_msgs/FluidPressure or sensor_msgs/Temperature (the same layout): slots stamp, value (the pressure or
    the temperature, then its variance)."""
    return header(Layout(), frame_id).field("value", "2d", 8).wire()


def magnetic_field(frame_id: str) -> Wire:
    """sensor_msgs/MagneticField: slots stamp, field (x y z), covariance (9)."""
    return header(Layout(), frame_id).field("field", "3d", 8).field("covariance", "9d", 8).wire()


def clock() -> Wire:
    """rosgraph_msgs/Clock: slot stamp."""
    return Layout().stamp().wire()
