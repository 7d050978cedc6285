"""What the vehicle's monitors tell the navigator's failsafes (no ROS): the estimator's status (the EKF failsafe,
and the position the position modes wait for) and the battery monitor's level (the battery failsafe).  The
navigator tells the ground stations and acts (control/failsafes.py); this room only carries the news across."""

from __future__ import annotations


class Monitors:
    """The estimator's and the battery's news to the navigator, on each of the vehicle's checks."""

    def __init__(self, estimator, battery, nav, telemetry):
        self.estimator, self.battery, self.nav, self.telemetry = estimator, battery, nav, telemetry

    def check(self):
        self._check_estimate()
        self._check_battery()

    def _check_estimate(self):
        """The position modes wait for a good position estimate; armed, one no longer good enough is the
        navigator's EKF failsafe, cleared when it is good again (or on disarming)."""
        e, nav = self.estimator, self.nav
        nav.take_position_estimate(e.why_not())
        ok = e.position_ok or not self.telemetry.armed
        if not ok and not nav.ekf_failsafe:
            nav.ekf_lost(e.why_not())
        elif ok and nav.ekf_failsafe:
            nav.ekf_back("position estimate good again" if e.position_ok else "disarmed")

    def _check_battery(self):
        """The battery monitor's failsafe level (mavlink/battery.py): a rise or a clearing, to the navigator."""
        b, armed = self.battery, self.telemetry.armed
        news = b.check(armed)
        if news == "cleared":
            self.nav.battery_failsafe_cleared()
        elif news:
            self.nav.battery_failsafe_rose(news, b.describe(), b.action(news), armed)
