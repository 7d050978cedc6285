"""The MAVLink parameter protocol (mavlink.io/en/services/parameter.html), without ROS: PARAM_REQUEST_LIST,
PARAM_REQUEST_READ and PARAM_SET answered from a ``ParameterStore`` the node provides.  A list request still owed
values the store does not know yet (the sim's, before their first refresh) is completed when they come, within
PARAM_PENDING_S of the vehicle's clock."""

from __future__ import annotations

import math
import struct

from . import mavlink2 as mav

PARAM_PENDING_S = 10.0        # how long a parameter list request waits for values not known yet
INTEGER_PARAM_TYPES = {mav.MAV_PARAM_TYPE_UINT8: ">xxxB", mav.MAV_PARAM_TYPE_INT8: ">xxxb",
                       mav.MAV_PARAM_TYPE_UINT16: ">xxH", mav.MAV_PARAM_TYPE_INT16: ">xxh",
                       mav.MAV_PARAM_TYPE_UINT32: ">I", mav.MAV_PARAM_TYPE_INT32: ">i"}


class ParameterStore:
    """The parameter protocol's view (override in the adapter): ids in a fixed order, values as floats."""

    def ids(self) -> list:
        return []

    def get(self, param_id: str):
        """(value as float, MAV_PARAM_TYPE) or None when not known (yet)."""
        return None

    def set(self, param_id: str, value: float, done):
        """Validate and apply; call done(ok, reason)."""
        done(False, "no parameters")

    def metadata(self) -> list:
        """What a ground station shows of each parameter (the component information's parameter file): dicts of
        name (the MAVLink id), description, unit, min, max, default, kind (bool, integer, double), ros_name, node
        and read_only."""
        return []


def param_set_value(value: float, param_type: int) -> float:
    """The number a PARAM_SET means.  The vehicle shows every parameter as REAL32, but a client that sends an
    integer type may encode it C-cast (the float holds the value) or bytewise (the float's bits hold it, as
    MAVSDK and QGroundControl do for a generic autopilot): an integer-valued float is taken as C-cast, anything
    else is decoded bytewise."""
    v = float(value)
    fmt = INTEGER_PARAM_TYPES.get(param_type)
    if fmt is None or not math.isfinite(v) or v == math.floor(v):
        return v                      # REAL32, C-cast, or not a number at all (refused by the store)
    (raw,) = struct.unpack(fmt, struct.pack(">f", v))
    return float(raw)


def text_field(value) -> str:
    """A MAVLink char[] field as text, up to its first NUL."""
    if isinstance(value, (bytes, bytearray)):
        value = value.decode("ascii", "replace")
    return value.split("\x00", 1)[0]


class ParamProtocol:
    """The three requests over one store.  ``refused(text)`` tells a ground station why (a STATUSTEXT) and
    counts; the caller has checked the addressing."""

    def __init__(self, store: ParameterStore, clock, refused):
        self.store = store
        self.clock = clock
        self.refused = refused
        self._pending = []           # (deadline, reply, ids) of list requests still owed values

    def value_message(self, param_id, index=None):
        got = self.store.get(param_id)
        if got is None:
            return None
        ids = self.store.ids()
        value, ptype = got
        return mav.MAVLink_param_value_message(param_id.encode(), float(value), ptype, len(ids),
                                               ids.index(param_id) if index is None else index)

    def on_request_list(self, msg, reply):
        missing = []
        for i, pid in enumerate(self.store.ids()):
            m = self.value_message(pid, i)
            if m is not None:
                reply(m)
            else:
                missing.append(pid)
        if missing:
            self._pending.append((self.clock() + PARAM_PENDING_S, reply, missing))

    def send_pending(self, now):
        """The values owed to list requests that have become known since."""
        keep = []
        for deadline, reply, missing in self._pending:
            still = []
            for pid in missing:
                m = self.value_message(pid)
                if m is not None:
                    reply(m)
                else:
                    still.append(pid)
            if still and now < deadline:
                keep.append((deadline, reply, still))
        self._pending = keep

    def on_request_read(self, msg, reply):
        ids = self.store.ids()
        if msg.param_index >= 0:
            pid = ids[msg.param_index] if msg.param_index < len(ids) else None
        else:
            pid = text_field(msg.param_id)
            pid = pid if pid in ids else None
        m = self.value_message(pid) if pid is not None else None
        if m is None:
            self.refused(f"Param {text_field(msg.param_id) or msg.param_index}: unknown", counted=False)
        else:
            reply(m)

    def on_set(self, msg, reply, broadcast):
        pid = text_field(msg.param_id)
        if pid not in self.store.ids():
            self.refused(f"Param {pid}: unknown")
            return

        def done(ok, reason=""):
            m = self.value_message(pid)
            if ok:
                if m is not None:
                    broadcast(m)            # every ground station sees the change
                return
            self.refused(f"{pid}: {reason}")
            if m is not None:
                reply(m)                    # always a PARAM_VALUE, with the value kept

        self.store.set(pid, param_set_value(msg.param_value, msg.param_type), done)
