"""What a vehicle looks like (scene.py, no ROS): shapes from the model's geometry and the current state, for the
live view (Foxglove) and RViz markers, which the viewer node makes of them."""
