"""The facts every node of a vehicle shares, declared once: its frame prefix, the model source (the same preset or
file the sim uses) and home, the NED origin.  Each node that needs one takes that Param (a node that shows it to a
ground station gives it its MAVLink id with ``shown_as``).  This module imports only ``aerostat_ros.param``: every
layer may read these defaults (the sensors' and the MAVLink vehicle's configs take home from here)."""

from dataclasses import replace

from aerostat_ros.param import Param

FRAME = (
    Param("frame_prefix", "", "prefix of every frame id this node writes or expects, e.g. 'aerostat1/' (default: "
          "none, frames odom and base_link)", read_only=True),
)

MODEL = (
    Param("model_preset", "demo_15m", "model parameter preset (demo_15m, stratospheric)", read_only=True),
    Param("model_params_file", "", "model parameter YAML (overrides model_preset when set)", read_only=True),
)

# what a controller or a ground station flies on: the estimator's odom/estimate, as a real vehicle, or the sim's odom
STATE_SOURCES = ("estimate", "truth")

HOME_LAT = Param("home_lat_deg", 31.025, "home latitude (WGS-84), the NED origin: the GNSS fix, the Earth field, "
                 "the estimator's origin, the ground station's home and the map are all about it; give every node "
                 "of a vehicle the same", unit="deg", low=-90.0, high=90.0, read_only=True)
HOME_LON = Param("home_lon_deg", 121.433, "home longitude (WGS-84)", unit="deg", low=-180.0, high=180.0,
                 read_only=True)
HOME_ALT = Param("home_alt_m", 0.0, "home altitude above mean sea level (default: the model's altitude_m, the "
                 "atmosphere it flies in: 0 for demo_15m, 20000 for stratospheric)", unit="m", low=-500.0,
                 high=60000.0, read_only=True)
HOME = (HOME_LAT, HOME_LON)


def shown_as(p: Param, mavlink_id: str) -> Param:
    """A shared Param as a node shows it to ground stations: the same fact, with a MAVLink id."""
    return replace(p, mavlink_id=mavlink_id)
