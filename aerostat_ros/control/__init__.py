"""Control of the aerostat, without ROS: the linear design on the model's own linearization (design.py), the
station-keeping and path-following controller (controller.py) and its parameter table (params.py)."""
