"""An MCAP writer in the ROS 2 profile (no ROS): schemas "ros2msg" with the full definitions, CDR messages, and
each channel's ``offered_qos_profiles`` metadata as rosbag2 writes it, so `ros2 bag play`, Foxglove, PlotJuggler
and rosbags open the file."""

from __future__ import annotations

from pathlib import Path

from .msgdefs import full_definition

PROFILE = "ros2"


def qos_yaml(reliable: bool = True, depth: int = 10, transient_local: bool = False) -> str:
    """offered_qos_profiles as rosbag2 writes it (a YAML list of one profile)."""
    return ("- history: 1\n"
            f"  depth: {int(depth)}\n"
            f"  reliability: {1 if reliable else 2}\n"
            f"  durability: {1 if transient_local else 2}\n"
            "  deadline:\n    sec: 2147483647\n    nsec: 4294967295\n"
            "  lifespan:\n    sec: 2147483647\n    nsec: 4294967295\n"
            "  liveliness: 1\n"
            "  liveliness_lease_duration:\n    sec: 2147483647\n    nsec: 4294967295\n"
            "  avoid_ros_namespace_conventions: false\n")


class Ros2McapWriter:
    """Channels by topic name; :meth:`write` takes serialized (CDR) messages."""

    def __init__(self, path: Path):
        from mcap.writer import CompressionType, Writer

        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "wb")
        self._writer = Writer(self._file, compression=CompressionType.ZSTD)
        self._writer.start(profile=PROFILE, library="aerostat_ros")
        self._schemas = {}
        self._encoders = {}
        self.channels = {}
        self.counts = {}
        self.sequence = 0

    def add_channel(self, topic: str, type_name: str, qos_profiles: str) -> int:
        if topic in self.channels:
            return self.channels[topic]
        if type_name not in self._schemas:
            pkg, _, name = type_name.split("/")
            self._schemas[type_name] = self._writer.register_schema(
                name=f"{pkg}/msg/{name}", encoding="ros2msg", data=full_definition(type_name).encode())
        cid = self._writer.register_channel(topic=topic, message_encoding="cdr", schema_id=self._schemas[type_name],
                                            metadata={"offered_qos_profiles": qos_profiles})
        self.channels[topic] = cid
        self.counts[topic] = 0
        return cid

    def write(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int):
        self.sequence += 1
        self._writer.add_message(channel_id=self.channels[topic], log_time=int(log_time_ns), data=bytes(data),
                                 publish_time=int(publish_time_ns), sequence=self.sequence)
        self.counts[topic] += 1

    def write_dict(self, topic: str, type_name: str, message: dict, log_time_ns: int,
                   qos_profiles: str | None = None):
        """A message given as plain data (nested dicts by field name), serialized to CDR here with
        mcap-ros2-support's encoder for the full definition: no ROS needed (the studies write this way)."""
        if topic not in self.channels:
            self.add_channel(topic, type_name, qos_profiles or qos_yaml())
        encoder = self._encoders.get(type_name)
        if encoder is None:
            from mcap_ros2._dynamic import serialize_dynamic

            pkg, _, name = type_name.split("/")
            encoder = serialize_dynamic(f"{pkg}/msg/{name}", full_definition(type_name))[f"{pkg}/msg/{name}"]
            self._encoders[type_name] = encoder
        self.write(topic, encoder(message), log_time_ns, log_time_ns)

    def close(self):
        """The file's summary and footer written and the file closed; an OSError (a full disk) is raised after the
        file is closed all the same."""
        if self._file is None:
            return
        f, self._file = self._file, None
        try:
            self._writer.finish()
        finally:
            try:
                f.close()
            except OSError:
                pass                              # the error that finish raised, or the same one again
