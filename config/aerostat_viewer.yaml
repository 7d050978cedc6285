# ROS parameters of the aerostat_viewer node (the live view: Foxglove WebSocket server and RViz markers).
/**/aerostat_viewer:   # any namespace (a fleet runs one per vehicle, on 8765 + k - 1)
  ros__parameters:
    foxglove: true
    foxglove_host: 127.0.0.1
    foxglove_port: 8765
    markers: true
    view_rate_hz: 10.0
    model_preset: demo_15m
    model_params_file: ""
