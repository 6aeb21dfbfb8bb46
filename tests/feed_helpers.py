"""What the rostest checkers that feed a node by hand share (imported from their folder)."""
import math
import time

import rospy
from geometry_msgs.msg import Quaternion
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu


def wait_for(test, condition, what, timeout_s=20.0, poll_s=0.02):
    """Polls `condition` until it holds; fails `test` naming `what` after `timeout_s` wall time."""
    deadline = time.time() + timeout_s
    while time.time() < deadline and not rospy.is_shutdown():
        if condition():
            return
        time.sleep(poll_s)
    test.fail("timed out waiting for " + what)


def yaw_quaternion(yaw):
    return Quaternion(0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def to_map(start, x, y):
    """A point of a robot's map frame in `map`, the map placed at `start` = (x, y, yaw)."""
    ox, oy, yaw = start
    return (ox + math.cos(yaw) * x - math.sin(yaw) * y, oy + math.sin(yaw) * x + math.cos(yaw) * y)


def from_map(start, x, y):
    """A point of `map` in a robot's map frame placed at `start` = (x, y, yaw)."""
    ox, oy, yaw = start
    dx, dy = x - ox, y - oy
    return (math.cos(yaw) * dx + math.sin(yaw) * dy, -math.sin(yaw) * dx + math.cos(yaw) * dy)


def publish_straight_drive(odom_pub, imu_pub, robot, start_s, samples, dt_s=0.01, speed_mps=0.2,
                           x0_m=0.0):
    """Wheel odometry along x at `speed_mps` from `x0_m` and a level IMU, `samples` of each from
    `start_s`."""
    for i in range(samples):
        stamp = rospy.Time.from_sec(start_s + dt_s * i)
        odom = Odometry()
        odom.header.stamp = stamp
        odom.header.frame_id = robot + "/odom"
        odom.pose.pose.position.x = x0_m + speed_mps * dt_s * i
        odom.pose.pose.orientation.w = 1.0
        odom_pub.publish(odom)
        imu = Imu()
        imu.header.stamp = stamp
        imu.header.frame_id = robot + "/base_link"
        imu.orientation.w = 1.0
        imu.linear_acceleration.z = 9.81
        imu_pub.publish(imu)
