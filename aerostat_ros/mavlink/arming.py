"""The vehicle's armed state, with one owner: the sim's answers to arm and disarm, and its latched armed topic, come
in here, and only here is ``Telemetry.armed`` written.  After an answer the latched sample may still be the older
one for a while, so the answer is trusted for ARMED_HOLD_S.  No ROS."""

from __future__ import annotations

import math

from .telemetry import Telemetry

ARMED_HOLD_S = 1.5        # after an arm answer, it is trusted over a sim armed sample that may be older


class Arming:
    """The armed flag of ``telemetry`` (what the heartbeat, the modes and the failsafes read), on ``clock``."""

    def __init__(self, telemetry: Telemetry, clock):
        self.telemetry, self.clock = telemetry, clock
        self._answer_at = -math.inf          # when the sim last accepted an arm or disarm (this clock)

    def answered(self, armed: bool):
        """The sim accepted an arm or disarm: the heartbeat shows it at once."""
        self.telemetry.armed = bool(armed)
        self._answer_at = self.clock()

    def take_sim(self, armed: bool):
        """The sim's armed topic: the armed state, unless an answer within ARMED_HOLD_S is newer."""
        if self.clock() - self._answer_at > ARMED_HOLD_S:
            self.telemetry.armed = bool(armed)
