"""The hull's gas and its envelope, ROS-free (docs/gas.md): the geometry, the film's and the gas's temperatures
(Farley's two-node model), the superpressure, and the ballonet's pump and valve with their controller."""
