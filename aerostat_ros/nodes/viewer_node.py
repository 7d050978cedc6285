"""aerostat_viewer: the vehicle seen live in Foxglove (a foxglove-sdk WebSocket server on 127.0.0.1:8765) and in
RViz (visualization_msgs/MarkerArray on `markers`, in the odom frame).  An adapter over aerostat_ros.view.scene:

* Foxglove: a SceneUpdate (`/<ns>/scene`: the hull as its spheroid, the nacelle, the sling, the thrust arrows in
  base_link; the wind and the controller's target in odom), the sim's own /tf and /tf_static transforms of this
  vehicle as FrameTransforms (`/<ns>/transforms`: odom -> base_link -> nacelle, base_link -> each thruster and
  sensor mount), a LocationFix from the home position (`/<ns>/location`), and the contract's topics as the ROS 2
  types they are (ros2msg schemas, CDR messages, as foxglove_bridge sends them: odometry, wrenches, thruster
  state, swing, wind, diagnostics) for the plot and diagnostics panels.  Log times are the transforms' stamps
  (sim time).
* RViz: the same shapes as markers in odom, placed by the same /tf transforms, so a fixed frame of `odom` shows
  them over the sim's frames.

The pose and the sling come from /tf alone (the transforms every ROS tool uses), so what is drawn is what RViz and
the recorder see.
"""

from __future__ import annotations

import math

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.serialization import serialize_message

from aerostat_ros import contract, frames
from aerostat_ros.nodes.guard import ThrottledLog, guarded, sized
from aerostat_ros.nodes.node_parameters import CheckedParameters, declare_with_model
from aerostat_ros.nodes.runner import run_node
from aerostat_ros.nodes.timing import Taps
from aerostat_ros.nodes.topics import prefixed, qos_of, seconds_of
from aerostat_ros.parameters.viewer import PARAMS
from aerostat_ros.recording.msgdefs import full_definition
from aerostat_ros.view.scene import vehicle_shapes

TAP_DEPTH = 1000       # messages a topic may hold between two ticks
FORWARDED = ("odom", "thrust_wrench", "aero_wrench", "sling_wrench", "thruster_state", "nacelle_joint_states",
             "nacelle_offset", "wind", "power_battery", "power_flow", "power_sun")   # as the ROS 2 types they are,
# for Foxglove's plots and panels


def ros2_channel(name: str, type_name: str):
    """A Foxglove channel of a ROS 2 type, as foxglove_bridge and rosbag2 give it: the ros2msg schema (the full
    definition, the recorder's) and CDR messages, so that panels keyed on ROS types know it."""
    import foxglove

    pkg, _, msg = type_name.split("/")
    schema = foxglove.Schema(name=f"{pkg}/msg/{msg}", encoding="ros2msg", data=full_definition(type_name).encode())
    return foxglove.Channel(name, schema=schema, message_encoding="cdr")


def quat_x_to(v):
    """(w, x, y, z) turning the x axis onto v (identity for a null v)."""
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v)
    if n < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0])
    v = v / n
    axis = np.cross([1.0, 0.0, 0.0], v)
    s, c = np.linalg.norm(axis), v[0]
    if s < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0]) if c > 0 else np.array([0.0, 0.0, 0.0, 1.0])
    half = math.atan2(s, c) / 2
    return np.concatenate([[math.cos(half)], axis / s * math.sin(half)])


class ViewerNode(CheckedParameters, Node):
    """aerostat_viewer: the Foxglove live view and the RViz markers of each vehicle."""
    def __init__(self, **kwargs):
        super().__init__("aerostat_viewer", namespace=contract.DEFAULT_NAMESPACE, **kwargs)
        p, self.model_params = declare_with_model(self, PARAMS)
        self.p = p
        self.sim = contract.load("aerostat_sim")
        fp = p["frame_prefix"]
        self.frame_world = prefixed(fp, self.sim.frames["world"])
        self.frame_body = prefixed(fp, self.sim.frames["body"])
        self.frame_nacelle = prefixed(fp, self.sim.frames["nacelle"])
        self.state = {}
        self.static = {}                               # child frame -> its /tf_static transform from base_link
        t = self.sim.topics
        # taken in batches at each tick (Taps: no executor callback per message), with room for a tick's worth
        self.taps = Taps.of(self)
        ctl = contract.load("aerostat_controller").topic("position_setpoint")
        self.inputs = {}
        for key, topic in [(k, t[k]) for k in FORWARDED + ("diagnostics", "tf", "tf_static")] + [("target", ctl)]:
            qos = qos_of(topic)
            qos.depth = max(qos.depth, TAP_DEPTH)
            take = self._take_tf if key in ("tf", "tf_static") else self._taker(key)
            self.inputs[key] = (self.taps.add(topic.msg_class, topic.name, qos, raw=True),
                                guarded(sized(take, topic.msg_class, topic.max_bytes), self._refused, key))
        self.refused = 0
        self.throttled = ThrottledLog(self.get_logger())
        self.server = None
        self.channels = {}
        if p["foxglove"]:
            self._start_foxglove(p["foxglove_host"], p["foxglove_port"])
        self.pub_markers = None
        if p["markers"]:
            from visualization_msgs.msg import MarkerArray

            self.pub_markers = self.create_publisher(MarkerArray, "markers", 10)
        self.create_timer(1.0 / p["view_rate_hz"], self._on_tick, clock=Clock(clock_type=ClockType.STEADY_TIME))

    # --- inputs -------------------------------------------------------------------------------------------
    def _taker(self, key):
        def take(msg):
            self.state[key] = msg
            ch = self.channels.get(key)
            if ch is not None and ch.has_sinks():           # made only for a connected client
                stamp = getattr(getattr(msg, "header", None), "stamp", None)
                ch.log(serialize_message(msg), log_time=int(seconds_of(stamp) * 1e9) if stamp else self._log_time())
        return take

    def _take_tf(self, msg):
        """This vehicle's transforms from /tf and /tf_static (a fleet shares the tree: the frame prefix tells)."""
        for t in msg.transforms:
            pair = (t.header.frame_id, t.child_frame_id)
            if pair == (self.frame_world, self.frame_body):
                self.state["tf_body"] = t
            elif pair == (self.frame_body, self.frame_nacelle):
                self.state["tf_nacelle"] = t
            elif t.header.frame_id == self.frame_body:
                self.static[t.child_frame_id] = t

    def _take_inputs(self):
        for sub, handle in self.inputs.values():
            for msg, _ in Taps.drain(sub):
                handle(msg)

    def _refused(self, key, exc):
        self.refused += 1
        self.throttled.warning(key, f"{key} refused ({self.refused} so far): {exc}")

    def _log_time(self) -> int:
        body = self.state.get("tf_body")
        return int(seconds_of(body.header.stamp) * 1e9) if body is not None else 0

    # --- Foxglove -----------------------------------------------------------------------------------------
    def _start_foxglove(self, host, port):
        import foxglove
        from foxglove.channels import FrameTransformsChannel, LocationFixChannel, SceneUpdateChannel

        self.server = foxglove.start_server(name="aerostat_ros", host=host, port=port)
        ns = self.get_namespace().rstrip("/")
        self.ch_scene = SceneUpdateChannel(f"{ns}/scene")
        self.ch_tf = FrameTransformsChannel(f"{ns}/transforms")
        self.ch_fix = LocationFixChannel(f"{ns}/location")
        for key in FORWARDED + ("diagnostics",):
            topic = self.sim.topic(key)
            self.channels[key] = ros2_channel(contract.resolve(topic.name, self.get_namespace()), topic.type)
        self.get_logger().info(f"foxglove server on {host}:{self.server.port}")

    def _foxglove(self, shapes, stamp_ns):
        from foxglove import messages as fm

        def pose(pos, q=(1.0, 0.0, 0.0, 0.0)):
            return fm.Pose(position=fm.Vector3(x=pos[0], y=pos[1], z=pos[2]),
                           orientation=fm.Quaternion(w=q[0], x=q[1], y=q[2], z=q[3]))

        ts = fm.Timestamp(stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000)
        entities = []
        for s in shapes:
            frame = self.frame_body if s.frame == "body" else self.frame_world
            color = fm.Color(r=s.color[0], g=s.color[1], b=s.color[2], a=s.color[3])
            kw = {}
            if s.kind in ("ellipsoid", "sphere"):
                kw["spheres"] = [fm.SpherePrimitive(pose=pose(s.points[0]), size=fm.Vector3(x=s.size[0], y=s.size[1],
                                                                                            z=s.size[2]), color=color)]
            elif s.kind == "line":
                kw["lines"] = [fm.LinePrimitive(pose=pose((0.0, 0.0, 0.0)), thickness=0.05,
                                                points=[fm.Point3(x=p[0], y=p[1], z=p[2]) for p in s.points],
                                                color=color)]
            else:
                start, end = np.asarray(s.points[0]), np.asarray(s.points[1])
                length = float(np.linalg.norm(end - start))
                kw["arrows"] = [fm.ArrowPrimitive(pose=pose(start, quat_x_to(end - start)), shaft_length=0.8 * length,
                                                  shaft_diameter=0.15, head_length=0.2 * length, head_diameter=0.4,
                                                  color=color)]
            entities.append(fm.SceneEntity(timestamp=ts, frame_id=frame, id=s.key, **kw))
        self.ch_scene.log(fm.SceneUpdate(entities=entities), log_time=stamp_ns)
        def frame_transform(t):
            tr, q = t.transform.translation, t.transform.rotation
            return fm.FrameTransform(timestamp=fm.Timestamp(t.header.stamp.sec, t.header.stamp.nanosec),
                                     parent_frame_id=t.header.frame_id, child_frame_id=t.child_frame_id,
                                     translation=fm.Vector3(x=tr.x, y=tr.y, z=tr.z),
                                     rotation=fm.Quaternion(w=q.w, x=q.x, y=q.y, z=q.z))

        tfs = [frame_transform(self.state["tf_body"]), frame_transform(self.state["tf_nacelle"])]
        tfs += [frame_transform(t) for t in self.static.values()]
        p = self.state["tf_body"].transform.translation
        self.ch_tf.log(fm.FrameTransforms(transforms=tfs), log_time=stamp_ns)
        lat, lon, alt = frames.ned_to_geodetic(frames.enu_to_ned([p.x, p.y, p.z]), self.p["home_lat_deg"],
                                               self.p["home_lon_deg"], self.p["home_alt_m"])
        self.ch_fix.log(fm.LocationFix(timestamp=ts, frame_id=self.frame_world, latitude=lat, longitude=lon,
                                       altitude=alt), log_time=stamp_ns)

    # --- RViz ---------------------------------------------------------------------------------------------
    def _markers(self, shapes, stamp):
        from visualization_msgs.msg import Marker, MarkerArray

        body = self.state["tf_body"].transform
        p, o = body.translation, body.rotation
        rot = frames.quat_to_matrix([o.w, o.x, o.y, o.z])
        origin = np.array([p.x, p.y, p.z])
        q_body = np.array([o.w, o.x, o.y, o.z])

        def world(pt, frame):
            return origin + rot @ np.asarray(pt) if frame == "body" else np.asarray(pt, dtype=float)

        out = MarkerArray()
        for k, s in enumerate(shapes):
            m = Marker()
            m.header.frame_id, m.header.stamp = self.frame_world, stamp
            m.ns, m.id, m.action = s.key, k, Marker.ADD
            m.color.r, m.color.g, m.color.b, m.color.a = (float(c) for c in s.color)
            m.pose.orientation.w = 1.0
            if s.kind in ("ellipsoid", "sphere"):
                m.type = Marker.SPHERE
                c = world(s.points[0], s.frame)
                m.pose.position.x, m.pose.position.y, m.pose.position.z = c.tolist()
                if s.frame == "body":
                    m.pose.orientation.w, m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z = \
                        q_body.tolist()
                m.scale.x, m.scale.y, m.scale.z = (float(v) for v in s.size)
            else:
                m.type = Marker.LINE_STRIP if s.kind == "line" else Marker.ARROW
                from geometry_msgs.msg import Point

                m.points = [Point(x=float(a), y=float(b), z=float(c)) for a, b, c in
                            (world(pt, s.frame) for pt in s.points)]
                m.scale.x, m.scale.y, m.scale.z = (0.05, 0.0, 0.0) if s.kind == "line" else (0.15, 0.4, 0.6)
            out.markers.append(m)
        self.pub_markers.publish(out)

    # --- the tick -----------------------------------------------------------------------------------------
    def _on_tick(self):
        self._take_inputs()
        body, nacelle = self.state.get("tf_body"), self.state.get("tf_nacelle")
        fox = self.server is not None and any(ch.has_sinks() for ch in (self.ch_scene, self.ch_tf, self.ch_fix))
        rviz = self.pub_markers is not None and self.pub_markers.get_subscription_count() > 0
        if body is None or nacelle is None or not (fox or rviz):      # no transforms yet, or nobody looking
            return
        th = self.state.get("thruster_state")
        thrust = list(th.effort) if th is not None and len(th.effort) == 4 else [0.0] * 4
        tilt = list(th.position) if th is not None and len(th.position) == 4 else [0.0] * 4
        n = nacelle.transform.translation
        offset = [n.x, n.y, n.z]
        p, q = body.transform.translation, body.transform.rotation
        values = thrust + tilt + offset + [p.x, p.y, p.z, q.w, q.x, q.y, q.z]
        if not all(math.isfinite(v) and abs(v) < 1e7 for v in values):
            return                                      # a held non-finite sample: draw nothing new
        wind, target = self.state.get("wind"), self.state.get("target")
        wind = [wind.vector.x, wind.vector.y, wind.vector.z] if wind is not None else None
        target = [target.pose.position.x, target.pose.position.y, target.pose.position.z] if target is not None \
            else None
        wind = wind if wind is not None and all(math.isfinite(v) and abs(v) < 1e3 for v in wind) else None
        target = target if target is not None and all(math.isfinite(v) and abs(v) < 1e7 for v in target) else None
        shapes = vehicle_shapes(self.model_params, thrust, tilt, offset, wind, [p.x, p.y, p.z], target)
        if fox:
            self._foxglove(shapes, self._log_time())
        if rviz:
            self._markers(shapes, body.header.stamp)

    def destroy_node(self):
        if self.server is not None:
            self.server.stop()
        self.taps.destroy()
        return super().destroy_node()


def main(args=None):
    return run_node("aerostat_viewer", ViewerNode, (OSError, ValueError, RuntimeError), args)


if __name__ == "__main__":
    import sys

    sys.exit(main())
