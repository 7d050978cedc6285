"""The battery as ground stations see it (aerostat_ros.mavlink.battery, no ROS): BATTERY_STATUS and SYS_STATUS carry
the sim's BatteryState values with MAVLink's units and signs (what QGroundControl's indicator and MAVProxy's
``bat`` show); the BATT_* failsafes fire at their thresholds and not before (the voltage after BATT_LOW_TIMER,
the capacity at once, critical before low), act as BATT_FS_*_ACT says (LAND), refuse arming, and clear once
disarmed and recharged; a bad battery state is refused and counted."""

import math

import pytest

from aerostat_ros.control.navigator import NavMode
from aerostat_ros.mavlink import mavlink2 as mav
from aerostat_ros.mavlink.battery import BatteryConfig
from aerostat_ros.mavlink.telemetry import TelemetryRejected
from aerostat_ros.mavlink.vehicle import Vehicle, VehicleConfig
from test_mavlink_estimator import built, texts
from test_mavlink_vehicle import Clock, Recorder

CELLS = 14


def battery_config(**changes):
    base = dict(batt_capacity_mah=0, batt_low_volt=0.0, batt_low_mah=0, batt_crt_volt=0.0, batt_crt_mah=0,
                batt_fs_low_act=0, batt_fs_crt_act=1, batt_low_timer_s=10)
    return BatteryConfig(**{**base, **changes})


def vehicle(**changes):
    clock = Clock()
    v = Vehicle(VehicleConfig(state_source="truth", battery=battery_config(**changes)), Recorder(), clock=clock)
    v.intake.take_pose(1.0, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0] * 3, [0.0] * 3, [0.0] * 3)
    return v, clock


def feed(v, voltage=52.0, current=-12.5, charge=300.0, capacity=577.0, t=1.0):
    soc = min(charge / capacity, 1.0) if capacity > 0.0 else 0.5
    v.intake.take_battery(t, voltage, current, charge, capacity, soc, [voltage / CELLS] * CELLS)


def test_battery_status_carries_the_sims_values_in_mavlinks_units():
    v, _ = vehicle()
    assert built(v, "BATTERY_STATUS") is None                       # nothing before the sim's battery is heard
    assert built(v, "SYS_STATUS").voltage_battery == 0xFFFF
    feed(v, voltage=52.5, current=-12.5, charge=288.5, capacity=577.0)
    b = built(v, "BATTERY_STATUS")
    assert b.voltages[:10] == [3750] * 10 and b.voltages_ext == [3750] * 4     # 14 cells: 10 + 4
    assert (sum(b.voltages) + sum(b.voltages_ext)) / 1000.0 == pytest.approx(52.5)   # QGC's sum
    assert b.current_battery == 1250                                 # 12.5 A out: positive, cA
    assert b.battery_remaining == 50                                 # %
    assert b.current_consumed == 288_500                             # mAh of 577 Ah
    assert b.time_remaining == pytest.approx(3600 * 288.5 / 12.5, abs=1)
    assert b.temperature == 0x7FFF and b.type == mav.MAV_BATTERY_TYPE_LIPO
    assert b.charge_state == mav.MAV_BATTERY_CHARGE_STATE_OK
    s = built(v, "SYS_STATUS")
    assert (s.voltage_battery, s.current_battery, s.battery_remaining) == (52500, 1250, 50)
    assert s.onboard_control_sensors_health & mav.MAV_SYS_STATUS_SENSOR_BATTERY
    feed(v, current=+100.0)                                          # charging: negative, and CHARGING
    b = built(v, "BATTERY_STATUS")
    assert b.current_battery == -10000 and b.time_remaining == 0
    assert b.charge_state == mav.MAV_BATTERY_CHARGE_STATE_CHARGING


def test_a_pack_of_more_cells_than_the_fields_puts_its_total_in_cell_0():
    v, _ = vehicle()
    v.intake.take_battery(1.0, 100.0, -1.0, 10.0, 20.0, 0.5, [100.0 / 24] * 24)
    b = built(v, "BATTERY_STATUS")
    assert b.voltages[:2] == [65534, 34466] and b.voltages[2] == 0xFFFF          # split above 65534 mV
    assert sum(x for x in b.voltages if x != 0xFFFF) == 100_000


def test_batt_capacity_sets_what_the_percentage_is_of():
    v, _ = vehicle(batt_capacity_mah=600_000)
    feed(v, charge=300.0, capacity=577.0)
    assert built(v, "BATTERY_STATUS").battery_remaining == 50
    assert built(v, "BATTERY_STATUS").current_consumed == 300_000


def test_the_voltage_failsafe_waits_for_the_timer_and_lands():
    v, clock = vehicle(batt_low_volt=49.0, batt_crt_volt=46.2, batt_fs_low_act=0, batt_fs_crt_act=1)
    v.telemetry.armed = True
    v.nav.set_mode(NavMode.LOITER)
    feed(v, voltage=48.9)                                            # below low
    v.due()                                                          # the timer starts at the first check
    clock.t += 9.0
    v.due()
    assert v.battery.failsafe == "" and v.nav.mode == NavMode.LOITER    # 9 s: not yet
    clock.t += 1.5
    out = v.due()
    assert v.battery.failsafe == "low" and v.nav.mode == NavMode.LOITER    # low: report only (action 0)
    assert any("Battery failsafe: low" in t for t in texts(out))
    assert "battery low" in v.nav.failsafe
    assert "Battery failsafe: low" in v.battery.prearm_failure()
    feed(v, voltage=46.0)
    v.due()
    clock.t += 10.5
    out = v.due()
    assert v.battery.failsafe == "critical" and v.nav.mode == NavMode.LAND      # critical: LAND
    assert any("Battery failsafe: critical" in t and "LAND" in t for t in texts(out))
    assert built(v, "BATTERY_STATUS").charge_state == mav.MAV_BATTERY_CHARGE_STATE_CRITICAL
    assert not built(v, "SYS_STATUS").onboard_control_sensors_health & mav.MAV_SYS_STATUS_SENSOR_BATTERY
    feed(v, voltage=48.0)                                            # between: the failsafe does not fall back
    clock.t += 20.0
    v.due()
    assert v.battery.failsafe == "critical"


def test_a_voltage_that_comes_back_before_the_timer_resets_it():
    v, clock = vehicle(batt_low_volt=49.0)
    feed(v, voltage=48.9)
    v.due()
    clock.t += 6.0
    v.due()
    feed(v, voltage=49.5)
    clock.t += 0.1
    v.due()
    feed(v, voltage=48.9)
    v.due()
    clock.t += 6.0
    v.due()
    assert v.battery.failsafe == ""                                  # 6 s + 6 s, not 10 in a row


def test_the_capacity_failsafe_fires_at_once_critical_before_low():
    v, clock = vehicle(batt_low_mah=100_000, batt_crt_mah=50_000, batt_fs_crt_act=1)
    v.telemetry.armed = True
    feed(v, charge=100.1)
    v.due()
    assert v.battery.failsafe == ""                                  # 100.1 Ah: above 100 000 mAh
    feed(v, charge=40.0)                                             # below both: critical, not low first
    v.due()
    assert v.battery.failsafe == "critical" and v.battery.failsafes == 1
    assert v.nav.mode == NavMode.LAND


def test_a_zero_timer_turns_the_voltage_failsafes_off():
    v, clock = vehicle(batt_low_volt=49.0, batt_low_timer_s=0)
    feed(v, voltage=10.0)
    v.due()
    clock.t += 100.0
    v.due()
    assert v.battery.failsafe == ""


def test_arming_is_refused_while_critical_is_above_low():
    v, _ = vehicle(batt_low_mah=500, batt_crt_mah=600)
    feed(v)
    assert "capacity failsafe critical > low" in v.prearm_failure()
    v2, _ = vehicle(batt_low_mah=600, batt_crt_mah=500)
    feed(v2)
    assert v2.prearm_failure() == ""


def test_the_failsafe_clears_once_disarmed_and_recharged():
    v, clock = vehicle(batt_low_mah=100_000)
    v.telemetry.armed = True
    feed(v, charge=50.0)
    v.due()
    assert v.battery.failsafe == "low"
    feed(v, charge=200.0)
    v.due()
    assert v.battery.failsafe == "low"                               # armed: it holds
    v.telemetry.armed = False
    out = v.due()
    assert v.battery.failsafe == "" and v.nav.failsafe == ""
    assert any("Battery failsafe cleared" in t for t in texts(out))


@pytest.mark.parametrize("values, says", [
    (dict(voltage=math.nan), "voltage"), (dict(voltage=-1.0), "voltage"), (dict(voltage=1e9), "voltage"),
    (dict(current=math.inf), "current"), (dict(charge=700.0), "charge"), (dict(capacity=0.0), "capacity"),
    (dict(t=-1.0), "time"),
])
def test_bad_battery_states_are_refused_counted_and_the_last_good_one_kept(values, says):
    v, _ = vehicle()
    feed(v)
    before = v.counters.telemetry_rejected
    with pytest.raises(TelemetryRejected, match=says):
        feed(v, **values)
    assert v.counters.telemetry_rejected == before + 1
    assert built(v, "BATTERY_STATUS").battery_remaining == 52           # 300 of 577 Ah, kept
    with pytest.raises(TelemetryRejected, match="cells"):
        v.intake.take_battery(1.0, 52.0, -1.0, 300.0, 577.0, 0.52, [3.7] * 5000)
