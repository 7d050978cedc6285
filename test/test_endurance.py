"""The endurance study (aerostat_ros.studies.endurance, aerostat-study endurance): the stratospheric preset held on
its station by the reference controller through the constrained allocator, on the energy its array and battery
have.  A battery big enough holds the night; one too small reaches its reserve, the thrust is limited and the hull
drifts with the wind (the case the same checks must fail); the energy in and out balances the battery's change;
bad arguments are refused in one line."""

import csv
import math

import numpy as np
import pytest

from aerostat_ros.cli.study import main
from aerostat_ros.energy.battery import Battery
from aerostat_ros.energy.config import energy_config_from
from aerostat_ros.model.params import preset
from aerostat_ros.studies.endurance import (HOLD_RADIUS_M, EnduranceTask, endurance_flight, largest_wind_held,
                                            sweep)

pytestmark = pytest.mark.slow
NIGHT = "2026-03-20T22:00:00Z"          # 22:00 local solar time at 0 E: the sun down for hours


def night_flight(capacity_wh, hours=0.5, wind=3.0):
    return endurance_flight(EnduranceTask(preset("stratospheric"), 30.0, 0.0, NIGHT, wind, hours=hours,
                                          energy={"battery_capacity_wh": capacity_wh,
                                                  "battery_max_discharge_c": 10.0}))


def test_a_big_battery_holds_the_night_and_a_small_one_does_not():
    big, small = night_flight(30_000.0), night_flight(150.0)     # the night's 0.6 kW: 10 min
    assert big.held and math.isnan(big.reserve_reached_h)
    assert big.max_distance_m < 5.0 and big.energy_kwh("solar_w") == 0.0
    assert not small.held and small.reserve_reached_h < 0.25
    assert small.max_distance_m > HOLD_RADIUS_M                     # limited thrust: it drifts with the wind
    # at the reserve by night the budget leaves the thrusters nothing: the allocator's cap is 0, so nothing is
    # commanded that the energy would then cut
    after = small.column("t_h") > small.reserve_reached_h + 0.05
    assert np.all(small.column("thrusters_w")[after] < 1.0) and np.all(small.column("thrust_scale")[after] == 1.0)
    assert np.all(big.column("thrusters_w")[big.column("t_h") > 0.1] > 50.0)
    assert largest_wind_held([big]) == {NIGHT: 3.0} and math.isnan(largest_wind_held([small])[NIGHT])


def test_the_energy_drawn_at_night_is_what_the_battery_lost():
    run = night_flight(30_000.0, hours=0.5)
    c = energy_config_from({"battery_capacity_wh": 30_000.0})
    battery = Battery(c.battery_capacity_wh, c.battery_cells_series, c.battery_ocv_soc, c.battery_ocv_cell_v,
                      c.battery_internal_resistance_ohm, c.battery_max_charge_c, c.battery_max_discharge_c,
                      c.battery_round_trip_efficiency, c.battery_initial_soc)
    drawn_kwh = run.energy_kwh("thrusters_w") + run.energy_kwh("hotel_w")
    soc = run.column("state_of_charge")
    lost_ah = (c.battery_initial_soc - soc[-1]) * battery.capacity_ah
    # the charge lost times the open-circuit voltage over it (the curve is near linear there; the sag at these
    # currents is a part in a thousand)
    given_kwh = lost_ah * battery.open_circuit_v(0.5 * (c.battery_initial_soc + soc[-1])) / 1000.0
    assert drawn_kwh > 0.3                                           # it works against the wind
    assert given_kwh == pytest.approx(drawn_kwh, rel=0.01)
    assert given_kwh != pytest.approx(1.1 * drawn_kwh, rel=0.01)   # a tenth more drawn would show


def test_a_sweep_says_which_wind_each_date_holds(tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main(["endurance", "--executor", "serial", "--no-progress", "--out", str(out), "--hours", "0.25",
                 "--date", NIGHT, "--wind", "1", "9", "--energy", "battery_capacity_wh=30000"]) == 0
    text = capsys.readouterr().out
    rows = list(csv.DictReader(open(out / "endurance_sweep.csv")))
    assert [(r["wind_speed_mps"], r["held"]) for r in rows] == [("1.0", "True"), ("9.0", "False")]
    assert "largest wind held through the flight from 2026-03-20: 1 m/s" in text      # 9 m/s: past the thrusters
    assert (out / "endurance_sweep.png").stat().st_size > 10_000


def test_one_flight_writes_its_series_and_figure(tmp_path, capsys):
    out = tmp_path / "one"
    assert main(["endurance", "--executor", "serial", "--no-progress", "--out", str(out), "--hours", "0.2",
                 "--date", "2026-06-21", "--wind", "2"]) == 0
    rows = list(csv.DictReader(open(out / "endurance.csv")))
    assert len(rows) == 12 and float(rows[-1]["t_h"]) == pytest.approx(0.2, abs=0.001)    # a minute apart, and the end
    assert (out / "endurance.png").stat().st_size > 10_000
    assert "held" in capsys.readouterr().out


@pytest.mark.parametrize("args, says", [
    (["--energy", "battery_capacity_wh"], "NAME=VALUE"),
    (["--energy", "no_such=1"], "NAME=VALUE"),
    (["--energy", "battery_capacity_wh=lots"], "not a double"),
    (["--energy", "battery_capacity_wh=nan"], "finite"),
    (["--date", "yesterday"], "ISO 8601"),
    (["--hours", "-1"], "positive"),
])
def test_bad_arguments_are_refused_in_one_line(args, says, tmp_path, capsys):
    assert main(["endurance", "--executor", "serial", "--out", str(tmp_path), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and says in err, err


def test_sweep_flights_come_back_in_order():
    runs = sweep(preset("stratospheric"), 30.0, 0.0, [NIGHT], [0.0, 2.0], 0.05, {})
    assert [r.task.wind_speed_mps for r in runs] == [0.0, 2.0]
