"""The aerostat_viewer node's parameters."""

from aerostat_ros.param import Param

from .common import FRAME, HOME, HOME_ALT, MODEL

PARAMS = (
    Param("foxglove", True, "serve the Foxglove live view", read_only=True),
    Param("foxglove_host", "127.0.0.1", "address the Foxglove WebSocket server binds", read_only=True),
    Param("foxglove_port", 8765, "its port (0: a free one, logged)", low=0, high=65535, read_only=True),
    Param("markers", True, "publish visualization_msgs/MarkerArray on markers", read_only=True),
    Param("view_rate_hz", 10.0, "scene, transforms and markers per second (wall time)",
          unit="Hz", low=0.1, high=100.0, read_only=True),
    *HOME, HOME_ALT,
) + FRAME + MODEL
