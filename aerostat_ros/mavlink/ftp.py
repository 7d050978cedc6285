"""MAVLink FTP (mavlink.io/en/services/ftp.html), the part this vehicle speaks: it serves a few files read-only
(the component information's JSON, mavlink/component_info.py): OpenFileRO, ReadFile, BurstReadFile,
TerminateSession, ResetSessions.  Every other request is answered at once: an open of another file or a listing
with FileNotFound, anything else with UnknownCommand, so that clients that try FTP first (MAVProxy's parameter
download asks for @PARAM/param.pck) fall back to the parameter protocol without waiting out their time-outs.
No ROS."""

from __future__ import annotations

import struct

from . import mavlink2 as mav

# the header of FILE_TRANSFER_PROTOCOL.payload and the codes used
FTP_HEADER = struct.Struct("<HBBBBBBI")       # seq, session, opcode, size, req_opcode, burst_complete, pad, offset
FTP_PAYLOAD = 251
FTP_DATA = FTP_PAYLOAD - FTP_HEADER.size      # 239 bytes of data a message
OP_TERMINATE_SESSION, OP_RESET_SESSIONS, OP_LIST_DIRECTORY, OP_OPEN_FILE_RO, OP_READ_FILE = 1, 2, 3, 4, 5
OP_BURST_READ_FILE = 15
FTP_OPEN_OPS = (OP_LIST_DIRECTORY, OP_OPEN_FILE_RO, 11, 14)   # and OpenFileWO, CalcFileCRC32
FTP_OP_ACK, FTP_OP_NAK = 128, 129
ERR_FAIL, ERR_INVALID_DATA_SIZE, ERR_INVALID_SESSION, ERR_NO_SESSIONS, ERR_EOF = 1, 3, 4, 5, 6
ERR_UNKNOWN_COMMAND, ERR_FILE_NOT_FOUND = 7, 10
MAX_SESSIONS = 4
BURST_MAX = 64                                # messages one BurstReadFile answers with (16 kB), then the client asks on


class FtpServer:
    """The files (name -> bytes; a request may give the name with or without a leading '/') and the open read
    sessions; ``answers(msg)`` is the list of FILE_TRANSFER_PROTOCOL replies to one request."""

    def __init__(self, files: dict | None = None):
        self.files = {name.lstrip("/"): bytes(data) for name, data in (files or {}).items()}
        self.sessions = {}                      # session id -> file name

    def answers(self, msg) -> list | None:
        """The replies to one request, or None for a payload too short to hold a header."""
        payload = bytes(msg.payload)
        if len(payload) < FTP_HEADER.size:
            return None
        seq, session, opcode, size, _, _, _, offset = FTP_HEADER.unpack_from(payload)
        data = payload[FTP_HEADER.size:FTP_HEADER.size + min(size, FTP_DATA)]

        def reply(op, body=b"", sess=session, at=offset, burst_complete=0, n=1):
            header = FTP_HEADER.pack((seq + n) & 0xFFFF, sess, op, len(body), opcode, burst_complete, 0, at)
            packed = header + body
            return mav.MAVLink_file_transfer_protocol_message(0, msg.get_srcSystem(), msg.get_srcComponent(),
                                                              list(packed) + [0] * (FTP_PAYLOAD - len(packed)))

        def nak(code):
            return [reply(FTP_OP_NAK, bytes([code]))]

        if opcode == OP_RESET_SESSIONS:
            self.sessions.clear()
            return [reply(FTP_OP_ACK)]
        if opcode == OP_TERMINATE_SESSION:
            if self.sessions.pop(session, None) is None:
                return nak(ERR_INVALID_SESSION)
            return [reply(FTP_OP_ACK)]
        if opcode == OP_OPEN_FILE_RO:
            name = data.split(b"\x00", 1)[0].decode("utf-8", errors="replace").lstrip("/")
            if name not in self.files:
                return nak(ERR_FILE_NOT_FOUND)
            if len(self.sessions) >= MAX_SESSIONS:
                return nak(ERR_NO_SESSIONS)
            new = next(k for k in range(256) if k not in self.sessions)
            self.sessions[new] = name
            return [reply(FTP_OP_ACK, struct.pack("<I", len(self.files[name])), sess=new, at=0)]
        if opcode in (OP_READ_FILE, OP_BURST_READ_FILE):
            name = self.sessions.get(session)
            if name is None:
                return nak(ERR_INVALID_SESSION)
            content = self.files[name]
            if offset >= len(content):
                return nak(ERR_EOF)
            if opcode == OP_READ_FILE:
                want = size if 0 < size <= FTP_DATA else FTP_DATA
                return [reply(FTP_OP_ACK, content[offset:offset + want])]
            out, at = [], offset
            while at < len(content) and len(out) < BURST_MAX:
                chunk = content[at:at + FTP_DATA]
                last = at + len(chunk) >= len(content) or len(out) + 1 == BURST_MAX
                out.append(reply(FTP_OP_ACK, chunk, at=at, burst_complete=int(last), n=len(out) + 1))
                at += len(chunk)
            return out
        return nak(ERR_FILE_NOT_FOUND if opcode in FTP_OPEN_OPS else ERR_UNKNOWN_COMMAND)
