#!/usr/bin/python3
"""rostest node: follower_node holds the scans that arrive before its lidar mount is known.

Feeds /follower/{scan,odom,imu} and /tf_static by hand (no simulator): 2 s of odometry, IMU and
20 scans, each scan acknowledged on frame_done, before /tf_static says where the lidar is; then
the mount and one more scan. Every one of the 21 scans must give a pose, in stamp order: none
is dropped.
"""
import math
import sys
import time
import unittest

import rospy
import rostest
from feed_helpers import publish_straight_drive, wait_for
from geometry_msgs.msg import PoseStamped, TransformStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, LaserScan
from std_msgs.msg import Header
from tf2_msgs.msg import TFMessage

ROBOT = "follower"
BEAMS = 360


def room_ranges(x):
    """Ranges of a 360-beam scan at (x, 0) in a 10 x 8 m room centred on the origin."""
    ranges = []
    for i in range(BEAMS):
        a = -math.pi + i * 2.0 * math.pi / BEAMS
        dx, dy = math.cos(a), math.sin(a)
        hits = [wall / d for wall, d in ((5.0 - x, dx), (-5.0 - x, dx), (4.0, dy), (-4.0, dy))
                if abs(d) > 1e-9 and wall / d > 0]
        ranges.append(min(hits))
    return ranges


class FollowerLateMount(unittest.TestCase):
    def setUp(self):
        self.poses, self.acks = [], []
        rospy.Subscriber("/%s/pose" % ROBOT, PoseStamped,
                         lambda m: self.poses.append(m.header.stamp.to_sec()))
        rospy.Subscriber("/%s/frame_done" % ROBOT, Header, lambda m: self.acks.append(m.stamp.to_sec()))
        self.scan = rospy.Publisher("/%s/scan" % ROBOT, LaserScan, queue_size=100)
        self.odom = rospy.Publisher("/%s/odom" % ROBOT, Odometry, queue_size=1000)
        self.imu = rospy.Publisher("/%s/imu" % ROBOT, Imu, queue_size=1000)
        self.tf_static = rospy.Publisher("/tf_static", TFMessage, queue_size=1, latch=True)

    def wait_for(self, condition, what, timeout_s=20.0):
        wait_for(self, condition, what, timeout_s)

    def send_scan(self, stamp_s):
        x = 0.2 * (stamp_s - 100.0)
        msg = LaserScan(header=Header(stamp=rospy.Time.from_sec(stamp_s), frame_id=ROBOT + "/lidar"),
                        angle_min=-math.pi, angle_increment=2.0 * math.pi / BEAMS,
                        angle_max=-math.pi + (BEAMS - 1) * 2.0 * math.pi / BEAMS,
                        range_min=0.1, range_max=30.0, ranges=room_ranges(x))
        self.scan.publish(msg)
        self.wait_for(lambda: any(abs(a - stamp_s) < 1e-6 for a in self.acks),
                      "frame_done of the scan at %.2f s" % stamp_s)

    def test_scans_before_the_mount_are_held_and_mapped(self):
        self.wait_for(lambda: self.scan.get_num_connections() > 0 and
                      self.odom.get_num_connections() > 0 and self.imu.get_num_connections() > 0,
                      "follower_node to subscribe", 30.0)
        # 2 s of driving along x at 0.2 m/s, a scan every 0.1 s among the odometry and IMU, all
        # before the mount: longer than the 1 s of odometry the node keeps behind the newest,
        # so a node that held only the scans would lose the first ones.
        early = []
        for step in range(20):
            start_s = 100.0 + 0.1 * step
            publish_straight_drive(self.odom, self.imu, ROBOT, start_s, 10, x0_m=0.2 * (start_s - 100.0))
            stamp_s = round(start_s + 0.1, 3)
            early.append(stamp_s)
            self.send_scan(stamp_s)
        time.sleep(0.3)
        self.assertEqual(self.poses, [], "a pose before the lidar mount was known")

        mount = TransformStamped()
        mount.header.frame_id = ROBOT + "/base_link"
        mount.child_frame_id = ROBOT + "/lidar"
        mount.transform.translation.z = 0.3
        mount.transform.rotation.w = 1.0
        self.tf_static.publish(TFMessage([mount]))
        time.sleep(0.5)  # the node's tf listener hears it
        publish_straight_drive(self.odom, self.imu, ROBOT, 102.0, 11, x0_m=0.4)
        self.send_scan(102.1)
        self.wait_for(lambda: len(self.poses) >= len(early) + 1, "%d poses" % (len(early) + 1))
        self.assertEqual([round(p, 3) for p in self.poses], early + [102.1])


if __name__ == "__main__":
    rospy.init_node("follower_late_mount_check")
    rostest.rosrun("multilevel_mapping", "follower_late_mount", FollowerLateMount, sys.argv)
