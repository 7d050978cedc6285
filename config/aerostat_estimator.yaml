# ROS parameters of the aerostat_estimator node that differ from its table's defaults (aerostat_ros/parameters/estimator.py;
# every parameter, its default, unit and range: docs/ros_interface.md).  None does: the defaults are the stack's.
# To change one, add it below with a comment saying why, e.g.
#     home_lat_deg: 48.137   # Munich (home is shared: give the sim, estimator, bridge and viewer the same)
/**/aerostat_estimator:   # any namespace (a fleet runs one per vehicle)
  ros__parameters: {}
