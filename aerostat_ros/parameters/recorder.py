"""The aerostat-record node's parameters."""

from aerostat_ros.param import Param

PARAMS = (
    Param("overwrite", False, "replace a file already at output (otherwise the recorder refuses to start)",
          read_only=True),
    Param("output", "", "the MCAP file to write (default runs/aerostat-<date>-<time>.mcap in the working directory)",
          read_only=True),
    Param("drain_rate_hz", 20.0, "how often the waiting messages are taken and written (wall clock)",
          unit="Hz", low=1.0, high=1000.0, read_only=True),
)
