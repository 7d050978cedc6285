"""Studies of the paper (Zhao et al. 2017): time responses (Figs. 6-25), the stability envelope (Fig. 26) and the
modes, for the demo aerostat or any parameter set.  Pure model code (no ROS); `aerostat-study` is the CLI.

Each study is a function that takes the model parameters, its grid, and optionally any
``concurrent.futures.Executor`` (a process pool by default; a Dask ``Client.get_executor()`` works the same), and
returns plain rows; writing CSV and PNG files is separate (``aerostat_ros.studies.output``)."""
