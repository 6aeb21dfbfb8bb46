#!/usr/bin/python3
"""rostest node /late_listener: subscribes to the follower's scan and ground truth 3 s after it
starts, and must still hear both from the first frame (stamp 0.1 s at the 10 Hz step), because
the simulator waits for it (wait_for_nodes). A simulator that started without it would be tens
of seconds of sim time ahead by then.
"""
import sys
import time
import unittest

import rospy
import rostest
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan


class SimWaitForNodes(unittest.TestCase):
    def test_first_frame_reaches_a_late_subscriber(self):
        time.sleep(3.0)  # wall time: the sim's clock does not run before we subscribe
        first = {}

        def keep_first(topic):
            return lambda msg: first.setdefault(topic, msg.header.stamp.to_sec())

        subs = [rospy.Subscriber("/follower/scan", LaserScan, keep_first("scan"), queue_size=100),
                rospy.Subscriber("/follower/ground_truth", Odometry, keep_first("ground_truth"),
                                 queue_size=100)]
        deadline = time.time() + 60.0
        while len(first) < 2 and time.time() < deadline and not rospy.is_shutdown():
            time.sleep(0.05)
        self.assertEqual(sorted(first), ["ground_truth", "scan"], "no frames heard in 60 s: did the simulator run its route before we subscribed?")
        for topic, stamp_s in first.items():
            self.assertLess(stamp_s, 0.15, "the first %s heard is at %.2f s sim time, not the "
                            "first frame: the simulator did not wait" % (topic, stamp_s))
        del subs


if __name__ == "__main__":
    rospy.init_node("late_listener")
    rostest.rosrun("multilevel_mapping", "sim_wait_for_nodes", SimWaitForNodes, sys.argv)
