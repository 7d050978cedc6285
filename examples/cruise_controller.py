"""A minimal controller for aerostat_ros: cruise at a forward speed and hold the heading's rate at zero.

It subscribes the sim's odometry and publishes a wrench request for the allocator, stamped with the odometry
it answers: that stamp is what the sim's controller lock-step waits for (README "Write a lock-step controller").
Its time is that stamp, so it needs no use_sim_time (with it, rclpy takes every /clock as a callback).

    .venv/bin/python examples/cruise_controller.py --ros-args -p speed_mps:=1.5
"""

import sys

import rclpy
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node

SURGE_GAIN_NS_PER_M = 200.0      # N of surge per m/s of speed error
YAW_DAMPING_NMS = 2000.0         # N m of yaw moment per rad/s of yaw rate
MAX_FORCE_N, MAX_MOMENT_NM = 150.0, 1000.0


def clip(value, limit):
    return max(-limit, min(limit, value))


class CruiseController(Node):
    def __init__(self):
        super().__init__("cruise_controller", namespace="/aerostat")
        self.speed_mps = self.declare_parameter("speed_mps", 1.0).value
        self.pub = self.create_publisher(WrenchStamped, "wrench_request", 10)
        self.create_subscription(Odometry, "odom", self.on_odom, 10)

    def on_odom(self, odom):
        u = odom.twist.twist.linear.x          # forward speed, base_link (FLU)
        r = odom.twist.twist.angular.z         # yaw rate, FLU
        cmd = WrenchStamped()
        cmd.header.stamp = odom.header.stamp   # the frame this answers
        cmd.header.frame_id = "base_link"
        cmd.wrench.force.x = clip(SURGE_GAIN_NS_PER_M * (self.speed_mps - u), MAX_FORCE_N)
        cmd.wrench.torque.z = clip(-YAW_DAMPING_NMS * r, MAX_MOMENT_NM)
        self.pub.publish(cmd)


def main(args=None):
    rclpy.init(args=args)
    node = CruiseController()
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
