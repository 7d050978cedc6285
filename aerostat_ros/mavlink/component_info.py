"""The component information protocol (mavlink.io/en/services/component_information.html), the part this vehicle
serves: COMPONENT_METADATA names a general metadata file, and that names the parameter metadata (each
parameter's description, unit, range, type and default, from the one parameter table), both JSON, read over
MAVLink FTP (mavlink/ftp.py) as QGroundControl fetches them.  No ROS.

COMPONENT_METADATA (id 397) is defined here: pymavlink 2.4.50's dialects do not have it yet.  The class is the one
mavgen makes of its definition (common.xml); registering it lets this vehicle send it and any pymavlink parser of
this process (the tests' ground stations) read it."""

from __future__ import annotations

import json
import struct

from . import mavlink2 as mav

MSG_ID_COMPONENT_METADATA = 397
GENERAL_FILE = "general.json"
PARAMETERS_FILE = "parameters.json"
COMP_METADATA_TYPE_GENERAL, COMP_METADATA_TYPE_PARAMETER = 0, 1
MFTP = "mftp://"                  # a file of this component over MAVLink FTP (the spec's URI scheme)


class MAVLink_component_metadata_message(mav.MAVLink_message):
    """COMPONENT_METADATA: the CRC32 and the MAVLink FTP URI of the component's general metadata file."""

    id = MSG_ID_COMPONENT_METADATA
    msgname = "COMPONENT_METADATA"
    fieldnames = ["time_boot_ms", "file_crc", "uri"]
    ordered_fieldnames = ["time_boot_ms", "file_crc", "uri"]
    fieldtypes = ["uint32_t", "uint32_t", "char"]
    fielddisplays_by_name: dict = {}
    fieldenums_by_name: dict = {}
    fieldunits_by_name: dict = {"time_boot_ms": "ms"}
    native_format = bytearray(b"<IIc")
    orders = [0, 1, 2]
    lengths = [1, 1, 1]
    array_lengths = [0, 0, 100]
    crc_extra = 182               # mavparse's of the definition (time_boot_ms, file_crc uint32; uri char[100])
    unpacker = struct.Struct("<II100s")
    instance_field = None
    instance_offset = -1

    def __init__(self, time_boot_ms: int, file_crc: int, uri: bytes):
        mav.MAVLink_message.__init__(self, MAVLink_component_metadata_message.id,
                                     MAVLink_component_metadata_message.msgname)
        self._fieldnames = MAVLink_component_metadata_message.fieldnames
        self._instance_field = None
        self._instance_offset = -1
        self.time_boot_ms = time_boot_ms
        self.file_crc = file_crc
        self._uri_raw = uri
        self.uri = uri.split(b"\x00", 1)[0].decode("ascii", errors="replace")

    def pack(self, mav_, force_mavlink1: bool = False) -> bytes:
        return self._pack(mav_, self.crc_extra, self.unpacker.pack(self.time_boot_ms, self.file_crc, self._uri_raw),
                          force_mavlink1=force_mavlink1)


mav.MAVLINK_MSG_ID_COMPONENT_METADATA = MSG_ID_COMPONENT_METADATA
mav.MAVLink_component_metadata_message = MAVLink_component_metadata_message
mav.mavlink_map.setdefault(MSG_ID_COMPONENT_METADATA, MAVLink_component_metadata_message)


def _crc_table():
    table = []
    for n in range(256):
        c = n
        for _ in range(8):
            c = (c >> 1) ^ 0xEDB88320 if c & 1 else c >> 1
        table.append(c)
    return table


_CRC_TABLE = _crc_table()


def crc32(data: bytes, state: int = 0) -> int:
    """The CRC32 COMPONENT_METADATA and the metadata files carry, as PX4 makes it and QGroundControl checks it
    (the reflected 0xEDB88320 polynomial, from 0, with no final inversion: not zlib's)."""
    for b in data:
        state = _CRC_TABLE[(state ^ b) & 0xFF] ^ (state >> 8)
    return state


def parameter_metadata(entries) -> bytes:
    """The parameter metadata file (QGroundControl's parameter.schema.json): one entry per parameter from
    ``entries`` (dicts of name, description, unit, min, max, default, kind, ros_name, node, read_only)."""
    parameters = []
    for e in entries:
        p = {"name": e["name"], "type": "Float", "shortDesc": e["description"],
             "longDesc": f"ROS parameter {e['ros_name']} of {e['node']}"
                         + (" (read-only: set at start)" if e["read_only"] else ""),
             "units": e["unit"], "group": e["name"].split("_", 1)[0], "rebootRequired": bool(e["read_only"]),
             "decimalPlaces": 0 if e["kind"] in ("integer", "bool") else 3}
        default = e["default"]
        if isinstance(default, (bool, int, float)):
            p["default"] = float(default)
        if e["kind"] == "bool":
            p["values"] = [{"value": 0, "description": "off"}, {"value": 1, "description": "on"}]
        else:
            if e["min"] is not None:
                p["min"] = float(e["min"])
            if e["max"] is not None:
                p["max"] = float(e["max"])
        parameters.append(p)
    return json.dumps({"version": 1, "parameters": parameters}, indent=1).encode()


def general_metadata(parameters: bytes, firmware_version: str) -> bytes:
    """The general metadata file (general.schema.json): who this is, and the parameter metadata's URI and CRC."""
    return json.dumps({
        "version": 1, "vendorName": "aerostat_ros", "modelName": "saucer aerostat (simulated)",
        "firmwareVersion": firmware_version, "hardwareVersion": "simulator",
        "metadataTypes": [{"type": COMP_METADATA_TYPE_PARAMETER, "uri": f"{MFTP}{PARAMETERS_FILE}",
                           "fileCrc": crc32(parameters)}],
    }, indent=1).encode()


class ComponentInformation:
    """The files a ground station reads (path -> bytes, for mavlink/ftp.py) and the COMPONENT_METADATA naming
    them."""

    def __init__(self, entries, firmware_version: str = "0"):
        parameters = parameter_metadata(entries)
        self.general = general_metadata(parameters, firmware_version)
        self.files = {GENERAL_FILE: self.general, PARAMETERS_FILE: parameters}

    def message(self, time_boot_ms: int):
        return MAVLink_component_metadata_message(int(time_boot_ms) & 0xFFFFFFFF, crc32(self.general),
                                                  f"{MFTP}{GENERAL_FILE}".encode())
