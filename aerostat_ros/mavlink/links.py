"""UDP links to ground stations: each configured endpoint is one socket with its own MAVLink parser and
sequence; what comes in on a link is answered on that link, to the peer it came from.

Endpoints are written like pymavlink's and MAVProxy's:
  udpout:HOST:PORT   send to HOST:PORT (a ground station listening there) from a socket bound to bind_address
  udpin:HOST:PORT    listen on HOST:PORT; send to every peer heard there in the last PEER_TIMEOUT_S

A peer becomes a stream target only once it has sent a valid MAVLink message (a signed one when signing is on),
at most ``max_peers`` per link, and it is dropped after PEER_TIMEOUT_S of silence: a datagram from a spoofed or
random source port earns nothing.  A newcomer to a full link takes the place of the peer heard least recently
(counted): senders that fill the table cannot lock out a ground station that comes later (signing is what keeps
strangers out).  Signing (MAVLink 2) keeps one replay table for the whole vehicle, keyed by the
sender's (link id, system, component) as the signing spec says, and a frame moves its stream's timestamp only
once its signature verifies.
"""

from __future__ import annotations

import hashlib
import os
import select
import socket
import struct
import sys
import time
from dataclasses import dataclass, field

from . import mavlink2

PEER_TIMEOUT_S = 10.0
MAX_PEERS = 8                       # per link (a ground station or two, an offboard API, a logger...)
SIGNING_NEW_STREAM_S = 60.0         # a new signed stream may start at most this far behind our signing clock
MAX_DATAGRAM = 65535
RECEIVE_BUFFER_BYTES = 1 << 20      # asked of the kernel; it caps this at net.core.rmem_max
# Linux counts the datagrams it dropped for a full receive buffer and hands the running total over with the
# next datagram received (socket(7), SO_RXQ_OVFL); Python's socket module does not name the option.
SO_RXQ_OVFL = getattr(socket, "SO_RXQ_OVFL", 40 if sys.platform.startswith("linux") else None)


class EndpointError(ValueError):
    """An endpoint string that names no link this bridge can open; the message says which and why."""


class SigningMAVLink(mavlink2.MAVLink):
    """pymavlink's parser with the MAVLink 2 signature check in the order the signing spec needs: the
    signature first, then the timestamp; a frame with a bad signature leaves the replay table untouched (in
    pymavlink 2.4 it stores the timestamp first, so one forged far-future frame locks the sender out)."""

    def check_signature(self, msgbuf, srcSystem, srcComponent):
        signing = self.signing
        h = hashlib.new("sha256")
        h.update(signing.secret_key)
        h.update(msgbuf[:-6])
        if h.digest()[:6] != msgbuf[-6:]:
            return False
        tlow, thigh = self.mav_sign_unpacker.unpack(msgbuf[-12:-6])
        timestamp = tlow + (thigh << 32)
        stream_key = (msgbuf[-13], srcSystem, srcComponent)       # (link id, system, component) of the sender
        last = signing.stream_timestamps.get(stream_key)
        if last is not None:
            if timestamp <= last:
                return False                                       # a replay, or out of order
        elif timestamp + SIGNING_NEW_STREAM_S * 1e5 < signing.timestamp:
            return False                                           # a new stream from too long ago
        signing.stream_timestamps[stream_key] = timestamp
        signing.timestamp = max(signing.timestamp, timestamp)
        return True


def parse_endpoint(text: str):
    """('udpout' | 'udpin', host, port) from 'udpout:127.0.0.1:14550'."""
    parts = text.strip().split(":")
    if len(parts) != 3 or parts[0] not in ("udpout", "udpin"):
        raise EndpointError(f"endpoint {text!r}: expected udpout:HOST:PORT or udpin:HOST:PORT")
    try:
        port = int(parts[2])
    except ValueError:
        raise EndpointError(f"endpoint {text!r}: port {parts[2]!r} is not a number") from None
    if not 0 < port < 65536:
        raise EndpointError(f"endpoint {text!r}: port out of range")
    return parts[0], parts[1], port


def load_signing_key(path: str) -> bytes:
    """The 32-byte MAVLink 2 signing key from a file: 64 hex digits, or else a passphrase whose SHA-256 is the
    key (as MAVProxy's `signing setup PASSPHRASE` and ArduPilot make it)."""
    text = open(path, "rb").read().strip()
    try:
        key = bytes.fromhex(text.decode("ascii"))
        if len(key) == 32:
            return key
    except (UnicodeDecodeError, ValueError):
        pass
    if not text:
        raise ValueError(f"signing key file {path} is empty")
    return hashlib.sha256(text).digest()


@dataclass
class Link:
    """One UDP link: its socket and parser, its fixed destinations (udpout) and the peers heard (udpin)."""
    name: str
    kind: str
    sock: socket.socket
    mav: object
    targets: list = field(default_factory=list)       # fixed destinations (udpout)
    peers: dict = field(default_factory=dict)         # address -> last heard (monotonic), valid senders only
    counts_drops: bool = False                        # the kernel reports its drops on this socket
    kernel_drops: int = 0                             # datagrams the kernel dropped, as last reported

    def prune(self, now):
        for addr in [a for a, t in self.peers.items() if now - t >= PEER_TIMEOUT_S]:
            del self.peers[addr]

    def destinations(self, now):
        self.prune(now)
        return list(dict.fromkeys(self.targets + list(self.peers)))


class Links:
    """The set of UDP links of one vehicle (system id, component 1)."""

    def __init__(self, endpoints, system_id: int, component_id: int = 1, bind_address: str = "127.0.0.1",
                 signing_key: bytes | None = None, allow_unsigned=None, max_peers: int = MAX_PEERS):
        self.links = []
        self.sent = 0
        self.send_errors = 0
        self.max_peers = max_peers
        self.peers_evicted = 0          # peers that made room for a newcomer on a full link (the least recently heard)
        self.signing = signing_key is not None
        replay_table = {}               # one for the vehicle: (link id, system, component) -> last timestamp
        for i, text in enumerate(endpoints):
            kind, host, port = parse_endpoint(text)
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            sock.setblocking(False)
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER_BYTES)
            counts_drops = _enable_drop_count(sock)
            if kind == "udpin":
                sock.bind((host, port))
                targets = []
            else:
                sock.bind((bind_address, 0))
                targets = [(host, port)]
            mav = SigningMAVLink(None, srcSystem=system_id, srcComponent=component_id)
            mav.robust_parsing = True
            if signing_key is not None:
                mav.signing.stream_timestamps = replay_table
                mav.signing.secret_key = signing_key
                mav.signing.sign_outgoing = True
                mav.signing.link_id = i
                mav.signing.timestamp = _signing_timestamp()
                mav.signing.allow_unsigned_callback = allow_unsigned
            self.links.append(Link(text, kind, sock, mav, targets, counts_drops=counts_drops))

    def close(self):
        for link in self.links:
            link.sock.close()

    @property
    def kernel_drops(self) -> int:
        """Datagrams the kernel dropped before the bridge could read them (receive buffer full), over all links,
        as reported with the datagrams received since; 0 where the platform does not report them."""
        return sum(link.kernel_drops for link in self.links)

    def refresh_kernel_drops(self):
        """Read each socket's drop count now from /proc/net/udp (Linux), without waiting for the next datagram
        to bring it (SO_RXQ_OVFL hands it over only with one)."""
        counts = _proc_udp_drops()
        for link in self.links:
            try:
                inode = os.fstat(link.sock.fileno()).st_ino
            except OSError:
                continue
            if inode in counts:
                link.kernel_drops = max(link.kernel_drops, counts[inode])

    @property
    def counts_drops(self) -> bool:
        return all(link.counts_drops for link in self.links)

    def receive(self, max_datagrams: int = 1000):
        """[(link, address, datagram)] of what is waiting, without blocking."""
        out = []
        for link in self.links:
            for _ in range(max_datagrams):
                try:
                    if link.counts_drops:
                        data, ancillary, _, addr = link.sock.recvmsg(MAX_DATAGRAM, _DROP_COUNT_SPACE)
                        _note_drops(link, ancillary)
                    else:
                        data, addr = link.sock.recvfrom(MAX_DATAGRAM)
                except (BlockingIOError, InterruptedError):
                    break
                except OSError:          # e.g. ICMP port unreachable reported on a udpout socket
                    continue
                out.append((link, addr, data))
        return out

    def wait_readable(self, timeout_s: float) -> bool:
        """Whether a datagram arrived on any link within timeout_s (select; no datagram is taken)."""
        if not self.links:
            return False
        ready, _, _ = select.select([link.sock for link in self.links], [], [], max(timeout_s, 0.0))
        return bool(ready)

    @staticmethod
    def parse(link: Link, data: bytes):
        """The messages of one datagram (pymavlink 'BAD_DATA' objects for what did not parse).  The parser is
        emptied after each datagram, so garbage cannot swallow the start of the next one."""
        mav = link.mav
        try:
            msgs = mav.parse_buffer(data) or []
        except Exception as exc:  # noqa: BLE001 - a parser exception is one more malformed datagram
            msgs = [mavlink2.MAVLink_bad_data(bytearray(data), f"parser error: {exc}")]
        mav.buf = bytearray()           # pymavlink keeps partial frames between calls
        mav.buf_index = 0
        mav.expected_length = mavlink2.HEADER_LEN_V1 + 2
        return msgs

    def send_to(self, link: Link, addr, msg):
        try:
            link.sock.sendto(msg.pack(link.mav), addr)
            self.sent += 1
        except OSError:
            self.send_errors += 1

    def broadcast(self, msg, now=None):
        now = time.monotonic() if now is None else now
        for link in self.links:
            dests = link.destinations(now)
            if not dests:
                continue
            buf = msg.pack(link.mav)
            for addr in dests:
                try:
                    link.sock.sendto(buf, addr)
                    self.sent += 1
                except OSError:
                    self.send_errors += 1

    def heard(self, link: Link, addr, now, msg) -> bool:
        """Note a peer on a link after it sent ``msg``; only a valid message (signed when signing is on) makes
        it a stream target, and only while the link has room.  True when the peer is (still) a target."""
        if msg.get_type() == "BAD_DATA" or (self.signing and not getattr(msg, "_signed", False)):
            return addr in link.peers
        if addr not in link.peers:
            link.prune(now)
            if len(link.peers) >= self.max_peers:
                del link.peers[min(link.peers, key=link.peers.get)]
                self.peers_evicted += 1
        link.peers[addr] = now
        return True

    def peer_count(self, now) -> int:
        for link in self.links:
            link.prune(now)
        return sum(len(link.peers) for link in self.links)


_DROP_COUNT_SPACE = socket.CMSG_SPACE(4) if hasattr(socket, "CMSG_SPACE") else 0


def _enable_drop_count(sock) -> bool:
    if SO_RXQ_OVFL is None or not _DROP_COUNT_SPACE:
        return False
    try:
        sock.setsockopt(socket.SOL_SOCKET, SO_RXQ_OVFL, 1)
    except OSError:
        return False
    return True


def _note_drops(link: Link, ancillary):
    for level, kind, data in ancillary:
        if level == socket.SOL_SOCKET and kind == SO_RXQ_OVFL and len(data) >= 4:
            link.kernel_drops = max(link.kernel_drops, struct.unpack("=I", data[:4])[0])


def _proc_udp_drops() -> dict:
    """socket inode -> drops, from /proc/net/udp and udp6 (empty where they do not exist)."""
    out = {}
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        try:
            with open(table) as f:
                next(f)
                for line in f:
                    cols = line.split()
                    if len(cols) >= 13:
                        out[int(cols[9])] = int(cols[12])
        except (OSError, ValueError, StopIteration):
            continue
    return out


def _signing_timestamp():
    """MAVLink 2 signing time: 10 us units since 2015-01-01 00:00 UTC."""
    return int((time.time() - 1420070400) * 1e5)
