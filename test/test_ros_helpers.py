"""The test helpers that wait for events (ros_helpers): a status read after a run is one published after it, a
query whose first answer a server drops is sent again until answered, and a step whose answer is lost is not
sent twice, its effect on /clock telling that it was taken.  Each has the case where the old way fails."""

import threading

import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.srv import GetParameters
from rclpy.task import Future
from rosgraph_msgs.msg import Clock
from std_srvs.srv import SetBool, Trigger

from ros_helpers import Probe, diagnostic_status, diagnostic_values, step_sim, wait_status


class Recorded:
    """What a probe has heard, without a ROS graph: the messages by topic, (received, message)."""

    def __init__(self, messages):
        self.messages = {"/diagnostics": [(float(k), m) for k, m in enumerate(messages)]}

    def wait_for(self, predicate, timeout=0.0):
        return predicate()


def status_array(stamp_s, name="aerostat_estimator", **values):
    msg = DiagnosticArray()
    msg.header.stamp = Time(sec=int(stamp_s), nanosec=int(round((stamp_s % 1.0) * 1e9)))
    msg.status = [DiagnosticStatus(name=name, values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])]
    return msg


def test_a_status_after_a_time_is_one_stamped_then_or_later_and_the_latest_alone_may_be_older():
    heard = Recorded([status_array(10.0, count=40), status_array(20.0, count=90),
                      status_array(25.0, name="aerostat_sim", count=7)])
    assert diagnostic_values(heard, "aerostat_estimator")["count"] == "90"          # the latest, from 20 s
    assert diagnostic_values(heard, "aerostat_estimator", after_s=20.0)["count"] == "90"
    assert diagnostic_values(heard, "aerostat_estimator", after_s=20.5) == {}        # none after the run's end
    msg, st = diagnostic_status(heard, "aerostat_sim", after_s=25.0)
    assert st.values[0].value == "7" and msg.header.stamp.sec == 25
    with pytest.raises(AssertionError, match="aerostat_estimator"):
        wait_status(heard, "aerostat_estimator", after_s=30.0)
    assert wait_status(heard, "aerostat_estimator", holds=lambda v: v["count"] == "90") == {"count": "90"}


def test_a_status_after_a_time_is_found_behind_other_nodes_statuses_on_other_clocks():
    wall_s = 1.8e9                                   # a node on the system clock beside one on sim time
    heard = Recorded([status_array(wall_s, name="aerostat_mavlink_bridge", count=3),
                      status_array(30.0, name="aerostat_sim", count=7)])
    assert diagnostic_values(heard, "aerostat_mavlink_bridge", after_s=wall_s - 1.0) == {"count": "3"}
    assert diagnostic_values(heard, "aerostat_sim", after_s=30.0) == {"count": "7"}
    assert diagnostic_values(heard, "aerostat_sim", after_s=wall_s) == {}


class Server:
    """Services in a node of the test process, spun in a thread of their own: a query (GetParameters), a request
    that must not go twice (SetBool) and a step (Trigger, publishing /clock one second on each step taken).  The
    first ``drop`` requests of each are carried out and their answers never sent, as a Fast DDS server does
    when it has not matched a new client's reply reader."""

    def __init__(self, ns, drop=1):
        from rclpy.callback_groups import ReentrantCallbackGroup
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node

        self.node = Node("helper_server", namespace=ns)
        self.ns, self.clock_topic = ns, f"{ns}/clock"
        self.taken = {"query": 0, "once": 0, "step": 0}
        self.drop = drop
        self.pub = self.node.create_publisher(Clock, self.clock_topic, 10)
        group = ReentrantCallbackGroup()                     # a request waiting for ever holds up no other
        self.node.create_service(GetParameters, f"{ns}/get_parameters", self._answer("query"), callback_group=group)
        self.node.create_service(SetBool, f"{ns}/once", self._answer("once"), callback_group=group)
        self.node.create_service(Trigger, f"{ns}/step", self._answer("step"), callback_group=group)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def _answer(self, kind):
        async def callback(request, response):
            self.taken[kind] += 1
            if kind == "step":
                self.pub.publish(Clock(clock=Time(sec=self.taken[kind])))
                response.success = True
            elif kind == "once":
                response.success = True
            if self.taken[kind] <= self.drop:
                await Future()                         # never done: this answer is never sent
            return response
        return callback

    def stop(self):
        self.executor.shutdown()
        self.thread.join(5)
        self.node.destroy_node()


@pytest.fixture
def server(ros, request):
    s = Server(f"/helpers_{request.node.name[-12:].replace('[', '_').replace(']', '_')}")
    yield s
    s.stop()


@pytest.fixture
def probe(server):
    p = Probe(f"helper_probe{server.ns.replace('/', '_')}")
    yield p
    p.destroy()


@pytest.mark.integration
def test_a_query_whose_first_answer_is_dropped_is_sent_again_and_answered(server, probe):
    answer = probe.first_answer(GetParameters, f"{server.ns}/get_parameters", GetParameters.Request(), timeout=10)
    assert answer is not None and server.taken["query"] == 2 and probe.resent == 1
    # once answered, the same client is kept: the next call goes once
    probe.call(GetParameters, f"{server.ns}/get_parameters", GetParameters.Request())
    assert server.taken["query"] == 3 and probe.resent == 1 and len(probe.clients) == 1
    # the failing case: a request not to go twice, sent once, its answer dropped: no answer, and it was carried
    # out once
    with pytest.raises(TimeoutError, match="did not answer"):
        probe.call(SetBool, f"{server.ns}/once", SetBool.Request(data=True), timeout=3)
    assert server.taken["once"] == 1


@pytest.mark.integration
def test_a_step_whose_answer_is_lost_is_taken_once_and_told_by_the_clock(server, probe):
    assert step_sim(probe, f"{server.ns}/step", clock_topic=server.clock_topic) is None        # its answer lost
    assert server.taken["step"] == 1 and probe.lost == 1 and probe.resent == 0
    answer = step_sim(probe, f"{server.ns}/step", clock_topic=server.clock_topic)
    assert answer.success and server.taken["step"] == 2 and probe.lost == 1
    # answered once: the probe no longer hears the clock, and a step goes once
    assert step_sim(probe, f"{server.ns}/step", clock_topic=server.clock_topic).success
    assert server.taken["step"] == 3 and not list(probe.node.subscriptions)
