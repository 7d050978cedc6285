"""MAVLink FTP (mavlink.io/en/services/ftp.html), the part this vehicle speaks: it serves no files, so every
request is answered at once, a session reset or end with an ACK, an open or a listing with FileNotFound, anything
else with UnknownCommand.  Clients that try FTP first (MAVProxy's parameter download) then fall back to the
parameter protocol without waiting out their time-outs.  No ROS."""

from __future__ import annotations

import struct

from . import mavlink2 as mav

# the header of FILE_TRANSFER_PROTOCOL.payload and the codes used
FTP_HEADER = struct.Struct("<HBBBBBBI")       # seq, session, opcode, size, req_opcode, burst_complete, pad, offset
FTP_PAYLOAD = 251
FTP_OP_TERMINATE_SESSION, FTP_OP_RESET_SESSIONS = 1, 2
FTP_OPEN_OPS = (3, 4, 11, 14)                 # ListDirectory, OpenFileRO, OpenFileWO, CalcFileCRC32
FTP_OP_ACK, FTP_OP_NAK = 128, 129
FTP_ERR_UNKNOWN_COMMAND, FTP_ERR_FILE_NOT_FOUND = 7, 10


def answer(msg):
    """The FILE_TRANSFER_PROTOCOL answer to one request, or None for a payload too short to hold a header."""
    payload = bytes(msg.payload)
    if len(payload) < FTP_HEADER.size:
        return None
    seq, session, opcode, _, _, _, _, offset = FTP_HEADER.unpack_from(payload)
    if opcode in (FTP_OP_TERMINATE_SESSION, FTP_OP_RESET_SESSIONS):
        reply_op, data = FTP_OP_ACK, b""
    else:
        reply_op = FTP_OP_NAK
        data = bytes([FTP_ERR_FILE_NOT_FOUND if opcode in FTP_OPEN_OPS else FTP_ERR_UNKNOWN_COMMAND])
    header = FTP_HEADER.pack((seq + 1) & 0xFFFF, session, reply_op, len(data), opcode, 0, 0, offset)
    body = header + data
    return mav.MAVLink_file_transfer_protocol_message(0, msg.get_srcSystem(), msg.get_srcComponent(),
                                                      list(body) + [0] * (FTP_PAYLOAD - len(body)))
