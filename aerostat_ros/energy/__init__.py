"""The energy models, ROS-free (docs/energy.md): time of day, the sun, the solar array on the hull, the battery,
the loads and the propellers' power."""
