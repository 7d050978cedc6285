"""Recording runs to MCAP in the ROS 2 profile (msgdefs.py, writer.py; no ROS) and reading them back (reader.py)."""
