"""What the vehicle's monitors tell the navigator's failsafes (no ROS): the estimator's status (the EKF failsafe,
and the position the position modes wait for) and the battery monitor's level (the battery failsafe).  The
navigator tells the ground stations and acts (control/failsafes.py); this room only carries the news across."""

from __future__ import annotations


GNSS_LOST = "EKF IMU0 stopped aiding: GNSS lost, the position coasts on the IMU"   # ArduPilot EKF3's words, first
GNSS_BACK = "EKF IMU0 is using GPS"


class Monitors:
    """The estimator's and the battery's news to the navigator, on each of the vehicle's checks."""

    def __init__(self, estimator, battery, nav, telemetry, say=None):
        self.estimator, self.battery, self.nav, self.telemetry = estimator, battery, nav, telemetry
        self.say = say or (lambda text, warning: None)      # a STATUSTEXT to the ground stations
        self.gnss_fresh = None                              # the last status's, once aligned (None: not yet)

    def check(self):
        self._check_gnss()
        self._check_estimate()
        self._check_battery()

    def _check_gnss(self):
        """The ground stations are told when the estimator stops fusing fixes and when it takes them again, as
        ArduPilot's EKF3 tells them ("stopped aiding", "is using GPS")."""
        e = self.estimator
        if not (e.in_use and e.fresh and e.status["aligned"]):
            return
        fresh = e.status["gnss_fresh"]
        if self.gnss_fresh is not None and fresh != self.gnss_fresh:
            self.say(GNSS_BACK if fresh else GNSS_LOST, not fresh)
        self.gnss_fresh = fresh

    def _check_estimate(self):
        """The position modes wait for a good position estimate; armed, one no longer good enough is the
        navigator's EKF failsafe, cleared when it is good again, or ended on disarming: then it says that the
        vehicle is disarmed and the estimate still not good enough, which is no 'all is well'."""
        e, nav = self.estimator, self.nav
        nav.take_position_estimate(e.why_not())
        ok = e.position_ok or not self.telemetry.armed
        if not ok and not nav.ekf_failsafe:
            nav.ekf_lost(e.why_not())
        elif ok and nav.ekf_failsafe:
            if e.position_ok:
                nav.ekf_back()
            else:
                nav.ekf_back(f"disarmed in {nav.mode.value}; the position estimate is still not good enough "
                             f"({e.why_not()})", cleared=False)

    def _check_battery(self):
        """The battery monitor's failsafe level (mavlink/battery.py): a rise or a clearing, to the navigator."""
        b, armed = self.battery, self.telemetry.armed
        news = b.check(armed)
        if news == "cleared":
            self.nav.battery_failsafe_cleared()
        elif news:
            self.nav.battery_failsafe_rose(news, b.describe(), b.action(news), armed)
