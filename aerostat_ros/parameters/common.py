"""The parameters every node of a vehicle declares alike: its frame prefix, and the model source (the same preset or
file the sim uses)."""

from aerostat_ros.param import Param

FRAME = (
    Param("frame_prefix", "", "prefix of every frame id this node writes or expects, e.g. 'aerostat1/' (default: "
          "none, frames odom and base_link)", read_only=True),
)

MODEL = (
    Param("model_preset", "demo_15m", "model parameter preset (demo_15m, stratospheric)", read_only=True),
    Param("model_params_file", "", "model parameter YAML (overrides model_preset when set)", read_only=True),
)
