"""The aerostat_mavlink_bridge node's parameters: the MAVLink vehicle's table (aerostat_ros.mavlink.params), then
the frame and the model.  Those with a MAVLink id, and the sim's (parameters/sim.py), are the vehicle's MAVLink
parameter table: every ground station sees them by that id."""

from aerostat_ros.mavlink.params import VEHICLE_PARAMS

from .common import FRAME, MODEL

PARAMS = VEHICLE_PARAMS + FRAME + MODEL


def mavlink_table() -> dict:
    """The vehicle's MAVLink parameters: {id: (owner, Param)}, owner "sim" (the sim node's, parameters/sim.py) or
    "bridge", the sim's first, each in its table's order; ValueError on an id given twice."""
    from . import sim

    out = {}
    for owner, table in (("sim", sim.PARAMS), ("bridge", PARAMS)):
        for p in table:
            if p.mavlink_id is None:
                continue
            if p.mavlink_id in out:
                raise ValueError(f"MAVLink parameter id {p.mavlink_id} given twice")
            out[p.mavlink_id] = (owner, p)
    return out
