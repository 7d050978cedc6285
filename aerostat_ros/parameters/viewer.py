"""The aerostat_viewer node's parameters."""

from aerostat_ros.param import Param

from .common import FRAME, MODEL

PARAMS = (
    Param("foxglove", True, "serve the Foxglove live view", read_only=True),
    Param("foxglove_host", "127.0.0.1", "address the Foxglove WebSocket server binds", read_only=True),
    Param("foxglove_port", 8765, "its port (0: a free one, logged)", low=0, high=65535, read_only=True),
    Param("markers", True, "publish visualization_msgs/MarkerArray on markers", read_only=True),
    Param("view_rate_hz", 10.0, "scene, transforms and markers per second (wall time)",
          unit="Hz", low=0.1, high=100.0, read_only=True),
    Param("home_lat_deg", 31.025, "home latitude for the map's LocationFix",
          unit="deg", low=-90.0, high=90.0, read_only=True),
    Param("home_lon_deg", 121.433, "home longitude", unit="deg", low=-180.0, high=180.0, read_only=True),
    Param("home_alt_m", 0.0, "home altitude (default: the model's altitude_m)", unit="m", low=-1000.0,
          high=100000.0, read_only=True),
) + FRAME + MODEL
