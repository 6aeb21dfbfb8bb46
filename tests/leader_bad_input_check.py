#!/usr/bin/python3
"""rostest node: leader_node skips bad clouds with a warning that names the problem and maps on.

Feeds /leader/{points,odom,imu} and /tf_static by hand (no simulator): a cloud in a frame tf
does not know, a cloud without a z field, a cloud older than the one before, a cloud of NaNs
only, and valid clouds in between. Each bad cloud must be acknowledged on frame_done without a
pose (the NaN cloud: with the pose from odometry), each valid one must give a pose, and the
node's log must name each problem. Camera images of a wrong encoding or size are skipped with
a warning too. With ~bad_model set (leader_bad_model.test), the images must get a warning that
the ramp detector is off, naming that model file and its problem, and the clouds are mapped
all the same.
"""
import math
import sys
import time
import unittest

import rospy
import rostest
from feed_helpers import publish_straight_drive, wait_for
import sensor_msgs.point_cloud2 as point_cloud2
from geometry_msgs.msg import PoseStamped, TransformStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import Image, Imu, PointField
from std_msgs.msg import Header
from tf2_msgs.msg import TFMessage

ROBOT = "leader"
LIDAR = ROBOT + "/lidar"


def room_points():
    """A 10 x 8 m room with 2.5 m walls and a floor, as seen by a 16-ring LiDAR at 0.5 m."""
    points = []
    for ring in range(16):
        elevation = math.radians(-15.0 + 2.0 * ring)
        for step in range(360):
            azimuth = math.radians(step)
            dx, dy, dz = (math.cos(elevation) * math.cos(azimuth),
                          math.cos(elevation) * math.sin(azimuth), math.sin(elevation))
            hits = []
            for wall, d in ((5.0, dx), (-5.0, dx), (4.0, dy), (-4.0, dy)):
                if abs(d) > 1e-9 and wall / d > 0:
                    hits.append(wall / d)
            if dz < 0:
                hits.append(-0.5 / dz)  # the floor, 0.5 m below the LiDAR
            if dz > 0:
                hits.append(2.0 / dz)  # the ceiling at 2.5 m
            r = min(hits)
            if r < 30.0:
                points.append((r * dx, r * dy, r * dz))
    return points


class LeaderBadInput(unittest.TestCase):
    def setUp(self):
        self.poses, self.acks, self.warnings = [], [], []
        rospy.Subscriber("/%s/pose" % ROBOT, PoseStamped, lambda m: self.poses.append(m.header.stamp.to_sec()))
        rospy.Subscriber("/%s/frame_done" % ROBOT, Header, lambda m: self.acks.append(m.stamp.to_sec()))
        rospy.Subscriber("/rosout", Log, self.on_log)
        self.points = rospy.Publisher("/%s/points" % ROBOT, point_cloud2.PointCloud2, queue_size=10)
        self.odom = rospy.Publisher("/%s/odom" % ROBOT, Odometry, queue_size=1000)
        self.imu = rospy.Publisher("/%s/imu" % ROBOT, Imu, queue_size=1000)
        self.tf_static = rospy.Publisher("/tf_static", TFMessage, queue_size=1, latch=True)
        self.image = rospy.Publisher("/%s/camera/image_raw" % ROBOT, Image, queue_size=10)
        self.bad_model = rospy.get_param("~bad_model", "")

    def on_log(self, msg):
        if msg.level >= Log.WARN:
            self.warnings.append(msg.msg)

    def wait_for(self, condition, what, timeout_s=20.0):
        wait_for(self, condition, what, timeout_s)

    def cloud(self, stamp_s, frame=LIDAR, points=None, fields=None):
        header = Header(stamp=rospy.Time.from_sec(stamp_s), frame_id=frame)
        points = room_points() if points is None else points
        if fields is None:
            return point_cloud2.create_cloud_xyz32(header, points)
        return point_cloud2.create_cloud(header, fields, points)

    def send(self, msg, expect_pose):
        """Publishes a cloud and waits for its acknowledgement; checks whether it gave a pose."""
        stamp_s = msg.header.stamp.to_sec()
        self.points.publish(msg)
        self.wait_for(lambda: any(abs(a - stamp_s) < 1e-6 for a in self.acks),
                      "frame_done of the cloud at %.2f s" % stamp_s)
        time.sleep(0.1)
        gave_pose = any(abs(p - stamp_s) < 1e-6 for p in self.poses)
        self.assertEqual(gave_pose, expect_pose, "cloud at %.2f s: pose %s" % (stamp_s, gave_pose))

    def test_bad_clouds_are_skipped_with_a_warning_and_mapping_goes_on(self):
        self.wait_for(lambda: self.points.get_num_connections() > 0 and
                      self.odom.get_num_connections() > 0, "leader_node to subscribe", 30.0)
        mount = TransformStamped()
        mount.header.frame_id = ROBOT + "/base_link"
        mount.child_frame_id = LIDAR
        mount.transform.translation.z = 0.5
        mount.transform.rotation.w = 1.0
        self.tf_static.publish(TFMessage([mount]))
        # Driving along x at 0.2 m/s from 100 s to 102 s (a standing robot's turns are not
        # looked at: the motion filter keeps the last one's result).
        publish_straight_drive(self.odom, self.imu, ROBOT, 100.0, 201)
        time.sleep(0.5)

        self.send(self.cloud(100.1, frame=ROBOT + "/nowhere"), expect_pose=False)
        self.wait_for(lambda: self.image.get_num_connections() > 0, "leader_node to subscribe to images")
        # A mono8 image, an rgb8 image with a third of its bytes, then a plain grey one.
        for stamp_s, encoding, size in ((100.15, "mono8", 320 * 240), (100.16, "rgb8", 320 * 240),
                                            (100.17, "rgb8", 320 * 240 * 3)):
            image = Image(header=Header(stamp=rospy.Time.from_sec(stamp_s), frame_id=ROBOT + "/camera_optical"),
                          height=240, width=320, encoding=encoding, step=size // 240,
                          data=bytes([128]) * size)
            self.image.publish(image)
        self.send(self.cloud(100.2), expect_pose=True)
        xy_only = [PointField("x", 0, PointField.FLOAT32, 1), PointField("y", 4, PointField.FLOAT32, 1)]
        self.send(self.cloud(100.3, fields=xy_only, points=[(1.0, 2.0)] * 100), expect_pose=False)
        self.send(self.cloud(100.4), expect_pose=True)
        self.send(self.cloud(100.35), expect_pose=False)  # older than the one before
        nan = float("nan")
        self.send(self.cloud(100.5, points=[(nan, nan, nan)] * 1000), expect_pose=True)
        self.send(self.cloud(100.6), expect_pose=True)

        time.sleep(0.5)
        log = "\n".join(self.warnings)
        expected_in_log = ["'%s/nowhere'" % ROBOT, "skipped", "older than the previous one",
                           "no usable point"]
        if self.bad_model:
            expected_in_log += ["the ramp detector is off (" + self.bad_model + ": the model does not "
                                "take a 1x3x120x160 input"]
        else:
            expected_in_log += ["has encoding 'mono8'", "76800 bytes, step 320 for 320x240 rgb8"]
        for expected in expected_in_log:
            self.assertIn(expected, log, "no warning naming it; the warnings:\n" + log)


if __name__ == "__main__":
    rospy.init_node("leader_bad_input_check")
    rostest.rosrun("multilevel_mapping", "leader_bad_input", LeaderBadInput, sys.argv)
