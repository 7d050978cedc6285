"""Hypothesis strategies for the fuzz harness: MAVLink messages of any type with any field values, numbers that
include every kind of trouble (NaN, inf, huge finite, negative, float32 edge), wrenches, thruster commands and
parameter mappings.  Shared by the ROS-free fuzz tests and the node fuzz tests."""

import math
import os

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from aerostat_ros.mavlink import mavlink2 as mav

# `make test`: a bounded run; `make fuzz` (FUZZ_SCALE=10): ten times the examples
SCALE = float(os.environ.get("FUZZ_SCALE", "1"))


def fuzz_settings(examples):
    return settings(max_examples=max(1, int(examples * SCALE)), deadline=None, derandomize=SCALE == 1,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
                    database=None)


FLOAT32_MAX = 3.4028234663852886e38
TROUBLE = [math.nan, math.inf, -math.inf, 0.0, -0.0, 1e-300, -1e-300, 1e20, -1e20, 1e167, 1e307, -1e307,
           1.7e308, -1.7e308, FLOAT32_MAX, -FLOAT32_MAX, 2.0 ** 31, -2.0 ** 31 - 1, 2.0 ** 63]

# any double, with the troublesome ones often
numbers = st.one_of(st.sampled_from(TROUBLE), st.floats(allow_nan=True, allow_infinity=True),
                    st.floats(-1e3, 1e3))
# what fits a MAVLink float field (float32): NaN and inf pack, huge doubles do not
float32s = st.one_of(st.sampled_from([math.nan, math.inf, -math.inf, 0.0, 1e20, -1e20, FLOAT32_MAX, -FLOAT32_MAX,
                                      2.0 ** 31, 1.0, 0.5, 21196.0]),
                     st.floats(width=32, allow_nan=True, allow_infinity=True), st.floats(-1e3, 1e3, width=32))

INT_BOUNDS = {"int8_t": (-2 ** 7, 2 ** 7 - 1), "uint8_t": (0, 2 ** 8 - 1), "int16_t": (-2 ** 15, 2 ** 15 - 1),
              "uint16_t": (0, 2 ** 16 - 1), "int32_t": (-2 ** 31, 2 ** 31 - 1), "uint32_t": (0, 2 ** 32 - 1),
              "int64_t": (-2 ** 63, 2 ** 63 - 1), "uint64_t": (0, 2 ** 64 - 1)}
TARGET_FIELDS = {"target_system", "target", "target_component"}


def _integers(kind, name):
    low, high = INT_BOUNDS[kind]
    edges = st.sampled_from([low, high, 0, 1])
    if name in TARGET_FIELDS:                       # mostly addressed to the vehicle, so that handlers run
        return st.one_of(st.sampled_from([0, 1, 1, 1]), st.integers(low, high))
    return st.one_of(edges, st.integers(low, high), st.integers(-3, 600).filter(lambda v: low <= v <= high))


def _field(kind, length, name):
    if kind == "char":
        return st.binary(max_size=max(length, 1))
    if kind in ("float", "double"):
        one = float32s if kind == "float" else numbers
    else:
        one = _integers(kind, name)
    return st.lists(one, min_size=length, max_size=length) if length else one


def message_of(cls):
    """A strategy for a message of pymavlink class ``cls`` with any packable field values."""
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths))
    fields = [_field(kind, lengths[name], name) for name, kind in zip(cls.fieldnames, cls.fieldtypes)]
    return st.tuples(*fields).map(lambda values: cls(*values))


# the messages a vehicle handles, and some it does not
HANDLED = ["HEARTBEAT", "COMMAND_LONG", "COMMAND_INT", "SET_MODE", "PARAM_REQUEST_LIST", "PARAM_REQUEST_READ",
           "PARAM_SET", "MISSION_REQUEST_LIST", "MISSION_COUNT", "MISSION_CLEAR_ALL", "MISSION_ITEM_INT",
           "MISSION_ITEM", "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_SET_CURRENT", "MANUAL_CONTROL",
           "SET_POSITION_TARGET_LOCAL_NED", "SET_POSITION_TARGET_GLOBAL_INT", "TIMESYNC", "PING",
           "FILE_TRANSFER_PROTOCOL"]
OTHERS = ["RC_CHANNELS_OVERRIDE", "STATUSTEXT", "GPS_INPUT"]
CLASSES = {name: getattr(mav, f"MAVLink_{name.lower()}_message") for name in HANDLED + OTHERS}
COMMANDS = [mav.MAV_CMD_COMPONENT_ARM_DISARM, mav.MAV_CMD_DO_SET_MODE, mav.MAV_CMD_REQUEST_MESSAGE,
            mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, mav.MAV_CMD_GET_HOME_POSITION,
            mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, mav.MAV_CMD_DO_REPOSITION,
            mav.MAV_CMD_NAV_RETURN_TO_LAUNCH, mav.MAV_CMD_NAV_LAND, mav.MAV_CMD_DO_SET_HOME,
            mav.MAV_CMD_DO_CHANGE_SPEED, mav.MAV_CMD_MISSION_START, mav.MAV_CMD_DO_SET_MISSION_CURRENT,
            mav.MAV_CMD_DO_PAUSE_CONTINUE, mav.MAV_CMD_DO_SET_STANDARD_MODE]


mavlink_messages = st.one_of(
    *[message_of(cls) for cls in CLASSES.values()],
    # commands the vehicle knows, with any parameters, long and int
    st.tuples(st.sampled_from(COMMANDS), st.lists(float32s, min_size=7, max_size=7)).map(
        lambda c: mav.MAVLink_command_long_message(1, 1, c[0], 0, *c[1])),
    st.tuples(st.sampled_from(COMMANDS), st.integers(0, 20), st.lists(float32s, min_size=4, max_size=4),
              st.integers(-2 ** 31, 2 ** 31 - 1), st.integers(-2 ** 31, 2 ** 31 - 1), float32s).map(
        lambda c: mav.MAVLink_command_int_message(1, 1, c[1], c[0], 0, 0, *c[2], c[3], c[4], c[5])),
    # parameter sets of the vehicle's own ids with any value and type
    st.tuples(st.sampled_from([b"SIM_RTF", b"MAN_Z_CENTER", b"SIM_LOCKSTEP", b"SR_ATTITUDE", b"NOPE"]), float32s,
              st.integers(0, 12)).map(lambda p: mav.MAVLink_param_set_message(1, 1, p[0], p[1], p[2])),
)

wrenches = st.lists(numbers, min_size=6, max_size=6)
odd_sizes = st.lists(numbers, min_size=0, max_size=9)


def _upload(items):
    """MISSION_COUNT, then the items (any fields, in order), as one ground station uploading."""
    count = mav.MAVLink_mission_count_message(1, 1, len(items), items[0].mission_type if items else 0)
    for seq, m in enumerate(items):
        m.seq, m.target_system, m.target_component = seq, 1, 1
    return [count] + items


mission_uploads = st.lists(st.one_of(
    message_of(mav.MAVLink_mission_item_int_message),
    # plausible ones: a supported command near home, with any parameters
    st.tuples(st.sampled_from([16, 17, 19, 20, 177, 178, 5001, 5003, 5100]), st.sampled_from([0, 2, 3, 5, 6]),
              st.lists(float32s, min_size=4, max_size=4), st.integers(310_000_000, 310_500_000),
              st.integers(1_214_000_000, 1_214_500_000), float32s).map(
        lambda c: mav.MAVLink_mission_item_int_message(1, 1, 0, c[1], c[0], 0, 1, *c[2], c[3], c[4], c[5],
                                                       0 if c[0] < 5000 else (2 if c[0] == 5100 else 1)))),
    min_size=0, max_size=6).map(_upload)


# --- ROS messages of any type, each field any value of its type (the generated class's SLOT_TYPES) ---------------
ROS_INT_BOUNDS = {"int8": (-2 ** 7, 2 ** 7 - 1), "uint8": (0, 2 ** 8 - 1), "byte": (0, 2 ** 8 - 1),
                  "char": (0, 2 ** 8 - 1), "int16": (-2 ** 15, 2 ** 15 - 1), "uint16": (0, 2 ** 16 - 1),
                  "int32": (-2 ** 31, 2 ** 31 - 1), "uint32": (0, 2 ** 32 - 1), "int64": (-2 ** 63, 2 ** 63 - 1),
                  "uint64": (0, 2 ** 64 - 1)}


def _ros_slot(slot, strings, depth):
    from rosidl_parser.definition import (AbstractNestedType, AbstractString, BasicType, NamespacedType)

    if isinstance(slot, AbstractNestedType):
        one = _ros_slot(slot.value_type, strings, depth + 1)
        size = getattr(slot, "size", None)
        if size is not None and not getattr(slot, "has_maximum_size", lambda: False)():
            return st.lists(one, min_size=size, max_size=size)
        return st.lists(one, max_size=3 if depth < 2 else 1)
    if isinstance(slot, AbstractString):
        return strings
    if isinstance(slot, NamespacedType):
        import importlib

        module = importlib.import_module(".".join(slot.namespaces))
        return ros_message_of(getattr(module, slot.name), strings, depth + 1)
    if isinstance(slot, BasicType):
        kind = slot.typename
        if kind == "boolean":
            return st.booleans()
        if kind == "float":
            return float32s
        if kind in ("double", "long double"):
            return numbers
        if kind == "octet":
            return st.binary(min_size=1, max_size=1)
        low, high = ROS_INT_BOUNDS[kind]
        return st.one_of(st.sampled_from([low, high, 0, 1, 2, 3, 4, 101, 255 if high >= 255 else high]),
                         st.integers(low, high))
    raise TypeError(f"no strategy for {slot!r}")


def ros_message_of(cls, strings=st.text(max_size=12), depth=0):
    """A strategy for a ROS message (or service request) of class ``cls``: every field any value its type takes,
    strings from ``strings``, sequences of up to three elements."""
    names = list(cls.get_fields_and_field_types())
    fields = [_ros_slot(slot, strings, depth) for slot in cls.SLOT_TYPES]

    def build(values):
        msg = cls()
        for name, value in zip(names, values):
            setattr(msg, name, value)
        return msg
    return st.tuples(*fields).map(build)
