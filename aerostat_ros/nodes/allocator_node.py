"""aerostat_allocator: wrench requests (base_link, FLU) to the four thruster commands, through the allocation
library (aerostat_ros.model.allocation), with the geometry and limits of the model parameter set the sim uses.

One command is published per accepted request, stamped like it, and with it the wrench the commanded thrusts
produce.  The tilt-rate limit spans the time between successive requests (their stamps, or this node's clock
when they carry none), so a controller running at the physics rate gets the per-step limit.
"""

from __future__ import annotations

import math
import sys

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node

from aerostat_ros import contract, frames
from aerostat_ros.model.allocation import Allocation, ConstrainedAllocator, PseudoInverseAllocator
from aerostat_ros.model.params import ParameterError
from aerostat_ros.model.state import WRENCH_SIZE
from aerostat_ros.model.thrusters import THRUSTER_COUNT, wrench_from_thrusters
from aerostat_ros.nodes.diagnostics import diagnostic_status
from aerostat_ros.nodes.guard import ThrottledLog
from aerostat_ros.nodes.node_parameters import CheckedParameters, declare_parameters, model_params_of
from aerostat_ros.nodes.runner import run_node
from aerostat_ros.nodes.topics import checked_subscription, prefixed, qos_of, quiet_publisher, seconds_of, vehicle_name
from aerostat_ros.parameters.allocator import PARAMS



class AllocatorNode(CheckedParameters, Node):
    """The allocator as a node.  On its own it is a process; the sim can also host one per vehicle in its own
    process (``allocator_in_process``), with the vehicle's model parameters (``model_params``) and its commands handed
    to the vehicle directly (``deliver``, called with each command after it is published)."""

    def __init__(self, model_params=None, deliver=None, **kwargs):
        self.contract = contract.load("aerostat_allocator")
        kwargs.setdefault("namespace", contract.DEFAULT_NAMESPACE)
        super().__init__(self.contract.node, **kwargs)
        p = declare_parameters(self, PARAMS)
        self.model_params = model_params if model_params is not None else model_params_of(p)
        self.deliver = deliver
        self.mode = p["mode"]
        self.use_rate_limit = p["use_tilt_rate_limit"]
        self.max_interval_s = p["max_rate_limit_interval_s"]
        self.allocator = self._make_allocator(p["force_weight"], p["moment_weight"])
        self._set_failed(p["thruster_failed"])
        self.add_on_set_parameters_callback(self._on_set_parameters)

        t = self.contract.topics
        self.frame_body = prefixed(p["frame_prefix"], self.contract.frames["body"])
        self.joints = list(t["thruster_command"].joints)
        self.pub_command = quiet_publisher(self, t["thruster_command"].msg_class, t["thruster_command"].name,
                                           qos_of(t["thruster_command"]))
        self.pub_achieved = quiet_publisher(self, t["achieved"].msg_class, t["achieved"].name, qos_of(t["achieved"]))
        self.pub_diag = self.create_publisher(t["diagnostics"].msg_class, t["diagnostics"].name,
                                              qos_of(t["diagnostics"]))
        req = t["wrench_request"]
        checked_subscription(self, req, self._on_request, lambda _key, exc: self._reject(repr(exc)), "request")
        checked_subscription(self, t["power_flow"], self._on_power_flow,
                             lambda _key, exc: self._reject_flow(repr(exc)), "flow")
        self.thrust_cap_n = math.inf            # the power budget's cap on every thrust (the sim's power/flow)
        self.flow_rejected = 0
        self.power_limited = False
        self.m_command = t["thruster_command"].msg_class()
        self.m_command.name = self.joints
        self.m_achieved = t["achieved"].msg_class()
        self.m_achieved.header.frame_id = self.frame_body

        self.throttled = ThrottledLog(self.get_logger())
        self.accepted = 0
        self.rejected = 0
        self.saturated_requests = 0
        self.last = None
        self._last_request_s = None
        self.create_timer(1.0, self._publish_diagnostics)
        self.get_logger().info(
            f"aerostat_allocator: {self.mode}, arm {self.model_params.derived.thruster_arm_m:g} m, "
            f"f_max {self.model_params.thrust_max_n:g} N, tilt rate limit "
            f"{self.model_params.tilt_rate_limit_radps:g} rad/s{'' if self.use_rate_limit else ' (off)'}")

    # --- parameters ---------------------------------------------------------------------------------------
    def _make_allocator(self, force_weight, moment_weight):
        if self.mode == "pseudo_inverse":
            return PseudoInverseAllocator(self.model_params)
        return ConstrainedAllocator(self.model_params, force_weight=force_weight,
                                    moment_weight=moment_weight if moment_weight > 0 else None)

    def _set_failed(self, flags):
        flags = list(flags)
        if len(flags) != THRUSTER_COUNT:
            raise ParameterError("thruster_failed", f"needs {THRUSTER_COUNT} booleans, got {len(flags)}")
        if any(flags) and self.mode != "constrained":
            raise ParameterError("thruster_failed", "thruster failures need mode 'constrained'")
        if self.mode == "constrained":
            for i, out in enumerate(flags):
                self.allocator.set_failed(i, out)
        self.failed = [bool(f) for f in flags]

    def _on_set_parameters(self, changes):
        values = {prm.name: prm.value for prm in changes}
        try:
            if "thruster_failed" in values:
                self._set_failed(values["thruster_failed"])
                self.get_logger().warning(f"failed thrusters now: {self._failed_names() or 'none'}")
            if "force_weight" in values or "moment_weight" in values:
                fw = values.get("force_weight", self.get_parameter("force_weight").value)
                mw = values.get("moment_weight", self.get_parameter("moment_weight").value)
                tilt = self.allocator.tilt_rad
                self.allocator = self._make_allocator(fw, mw)
                self.allocator.tilt_rad = tilt
                self._set_failed(self.failed)
        except (ParameterError, ValueError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        if "use_tilt_rate_limit" in values:
            self.use_rate_limit = values["use_tilt_rate_limit"]
        if "max_rate_limit_interval_s" in values:
            self.max_interval_s = values["max_rate_limit_interval_s"]
        return SetParametersResult(successful=True)

    def _failed_names(self):
        return ", ".join(j for j, out in zip(self.joints, self.failed) if out)

    # --- the power budget ---------------------------------------------------------------------------------
    def _reject_flow(self, text):
        self.flow_rejected += 1
        self.throttled.warning("flow", f"power/flow refused ({self.flow_rejected} so far), keeping the thrust cap of "
                                       f"{self.thrust_cap_n:g} N: {text}")

    def _on_power_flow(self, msg):
        """The thrust cap the energy left allows (the sim's power/flow, labelled ``thrust_cap_n``): every thrust is
        allocated within it; a message without it, or a cap that is not a number >= 0, is refused, the last kept."""
        labels = msg.layout.dim[0].label.split(",") if msg.layout.dim else []
        if "thrust_cap_n" not in labels or labels.index("thrust_cap_n") >= len(msg.data):
            self._reject_flow(f"no thrust_cap_n among its labels {labels}")
            return
        cap = float(msg.data[labels.index("thrust_cap_n")])
        if not (math.isfinite(cap) and cap >= 0.0):
            self._reject_flow(f"thrust_cap_n = {cap!r}: a finite number >= 0 N")
            return
        self.thrust_cap_n = cap
        if self.mode == "constrained":
            self.allocator.set_thrust_cap(cap)

    def _watch_power(self, a):
        limited = bool(a.power_limited)
        if limited and not self.power_limited:
            self.get_logger().warning(f"the power budget caps every thrust at {self.thrust_cap_n:.1f} N (of "
                                      f"{self.model_params.thrust_max_n:g}): the request is shared out within it")
        elif self.power_limited and not limited:
            self.get_logger().info("the power budget no longer caps the thrust")
        self.power_limited = limited

    # --- requests -----------------------------------------------------------------------------------------
    def _reject(self, text):
        self.rejected += 1
        self.throttled.warning("request", f"wrench request rejected ({self.rejected} so far): {text}")

    def _on_request(self, msg):
        if msg.header.frame_id != self.frame_body:
            self._reject(f"frame_id must be '{self.frame_body}' (FLU), got '{msg.header.frame_id}'")
            return
        f, m = msg.wrench.force, msg.wrench.torque
        flu = np.array([f.x, f.y, f.z, m.x, m.y, m.z], dtype=float)
        if not np.all(np.isfinite(flu)):
            self._reject(f"non-finite values {flu.tolist()}")
            return
        stamp_s = seconds_of(msg.header.stamp)
        now_s = stamp_s if stamp_s > 0 else self.get_clock().now().nanoseconds * 1e-9
        dt_s = None
        if self.use_rate_limit and self._last_request_s is not None:
            gap = now_s - self._last_request_s
            dt_s = gap if 0 <= gap <= self.max_interval_s else None
        tau_frd = frames.wrench_flu_to_frd(flu[:3], flu[3:])
        try:
            a = (self.allocator.allocate(tau_frd, dt_s) if self.mode == "constrained"
                 else self._pseudo_inverse(tau_frd))
        except ValueError as exc:
            self._reject(str(exc))
            return
        self._last_request_s = now_s
        self.accepted += 1
        self.last = a
        self._watch_power(a)
        if not a.feasible:
            self.saturated_requests += 1

        c = self.m_command
        c.header.stamp = msg.header.stamp if stamp_s > 0 else self.get_clock().now().to_msg()
        c.position = a.tilt_rad.tolist()
        c.effort = a.thrust_n.tolist()
        w = self.m_achieved
        w.header.stamp = c.header.stamp
        force, torque = frames.wrench_frd_to_flu(a.achieved)
        w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = force.tolist()
        w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z = torque.tolist()
        self.pub_achieved.publish(w)           # first: the controller has it before the frame the command moves
        self.pub_command.publish(c)
        if self.deliver is not None:           # last: in a lock-step the vehicle may step on at once
            self.deliver(c)

    def _pseudo_inverse(self, tau_frd):
        """docs/model.md §9.2 with each thrust clipped at f_max (the sim refuses more), and the achieved wrench told
        as is."""
        a = self.allocator.allocate(tau_frd)
        f_max = self.model_params.thrust_max_n
        limit = min(f_max, self.thrust_cap_n)
        if np.all(a.thrust_n <= limit):
            return a
        thrust = np.minimum(a.thrust_n, limit)
        achieved = wrench_from_thrusters(thrust, a.tilt_rad, self.model_params.derived.thruster_arm_m)
        return Allocation(thrust, a.tilt_rad, achieved, tau_frd - achieved, False, a.thrust_n >= f_max,
                          a.tilt_rate_limited, 0, bool(limit < f_max))

    # --- diagnostics --------------------------------------------------------------------------------------
    def _publish_diagnostics(self):
        msg = self.pub_diag.msg_type()
        msg.header.stamp = self.get_clock().now().to_msg()
        a = self.last
        residual = np.zeros(WRENCH_SIZE) if a is None else a.residual
        if a is not None and not a.feasible:
            level, message = "warn", "request beyond the thrusters' reach: closest wrench sent"
        elif any(self.failed):
            level, message = "warn", f"running without {self._failed_names()}"
        elif self.power_limited:
            level, message = "warn", f"the power budget caps every thrust at {self.thrust_cap_n:.1f} N"
        else:
            level, message = "ok", "no request yet" if a is None else "request met"

        def names(flags):
            return ",".join(j for j, x in zip(self.joints, flags) if x)

        values = {
            "mode": self.mode,
            "requests_accepted": str(self.accepted),
            "requests_rejected": str(self.rejected),
            "requests_saturated": str(self.saturated_requests),
            "feasible": "" if a is None else str(a.feasible).lower(),
            "residual_force_n": f"{min(math.hypot(*residual[:3]), sys.float_info.max):.6g}",
            "residual_moment_nm": f"{min(math.hypot(*residual[3:]), sys.float_info.max):.6g}",
            "thrust_saturated": "" if a is None else names(a.thrust_saturated),
            "tilt_rate_limited": "" if a is None else names(a.tilt_rate_limited),
            "failed_thrusters": names(self.failed),
            "iterations": "0" if a is None else str(a.iterations),
            "thrust_cap_n": f"{min(self.thrust_cap_n, self.model_params.thrust_max_n):.3f}",
            "power_limited": str(self.power_limited).lower(),
            "power_flow_rejected": str(self.flow_rejected),
        }
        st = diagnostic_status("aerostat_allocator", vehicle_name(self), level, message, values)
        msg.status = [st]
        self.pub_diag.publish(msg)


def main(args=None):
    return run_node("aerostat_allocator", AllocatorNode, (ParameterError, OSError), args)


if __name__ == "__main__":
    sys.exit(main())
