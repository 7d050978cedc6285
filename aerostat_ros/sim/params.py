"""The stepper's parameters in one table (``aerostat_ros.param.Param``), as control/params.py holds the
controller's: the publishing and /clock rates, the pace, and the lock-steps.  ``SteppingConfig`` (sim/stepping.py)
takes its defaults from here; the sim node's table (parameters/sim.py) shows each in its place."""

from aerostat_ros.param import Param

STEPPING_PARAMS = (
    Param("publish_rate_hz", 50.0, "output publishing rate (sim time)",
          unit="Hz", low=0.1, high=1000.0, mavlink_id="SIM_PUB_HZ"),
    Param("real_time_factor", 1.0, "sim seconds per wall second; 0 = as fast as possible",
          low=0.0, high=10000.0, mavlink_id="SIM_RTF"),
    Param("lockstep", False, "advance only on the step service", mavlink_id="SIM_LOCKSTEP"),
    Param("lockstep_steps", 1, "physics steps per step-service call (at most MAX_LOCKSTEP_STEPS: one call stays "
          "under about half a second of wall time)", low=1, high=10000, mavlink_id="SIM_LOCK_STEPS"),
    Param("clock_rate_hz", 100.0, "/clock rate, Hz of sim time (at most physics_rate_hz), and with every published "
          "frame; in the step-service lock-step /clock goes out every physics step",
          unit="Hz", low=1.0, high=5000.0, read_only=True),
    Param("controller_lockstep", False, "wait for the controller: after each published frame advance only once a "
          "thruster command stamped at or after it has arrived (or the timeout)"),
    Param("controller_timeout_s", 1.0, "wall seconds a controller lock-step frame waits for its command before it "
          "goes on with the last one (counted)", unit="s", low=0.001, high=60.0),
)
