#!/usr/bin/python3
"""rostest nodes for sim_lockstep_consumer.test.

`--listener` (/early_listener) subscribes to the follower's scan, odometry and IMU at once, as a
rosbag recorder does. The test node (/slow_consumer) is the follower's lockstep consumer: it
advertises /follower/frame_done first, subscribes to the sensor topics only 3 s later and
acknowledges every scan. It must still hear the first frame (stamp 0.0 s; the next is 0.1 s)
and then every scan in order: a simulator that counts the listener as the follower's consumer
starts as soon as the ack has a publisher, and the consumer misses the first frames.
"""
import sys
import threading
import time
import unittest

import rospy
import rostest
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, LaserScan
from std_msgs.msg import Header

SCANS = 30


def subscribe_sensors(on_scan):
    return [rospy.Subscriber("/follower/scan", LaserScan, on_scan, queue_size=1000),
            rospy.Subscriber("/follower/odom", Odometry, lambda _: None, queue_size=1000),
            rospy.Subscriber("/follower/imu", Imu, lambda _: None, queue_size=1000)]


class SimLockstepConsumer(unittest.TestCase):
    def test_a_consumer_that_acknowledges_before_it_subscribes_hears_the_first_frame(self):
        ack = rospy.Publisher("/follower/frame_done", Header, queue_size=100)
        time.sleep(3.0)  # wall time: the sim's clock does not run before we subscribe
        stamps = []
        heard = threading.Event()

        def on_scan(msg):
            stamps.append(msg.header.stamp.to_sec())
            ack.publish(Header(stamp=msg.header.stamp, frame_id="slow_consumer"))
            if len(stamps) >= SCANS:
                heard.set()

        subs = subscribe_sensors(on_scan)
        heard.wait(60.0)
        self.assertGreaterEqual(len(stamps), SCANS, "%d scans heard in 60 s" % len(stamps))
        self.assertLess(stamps[0], 0.05, "the first scan heard is at %.2f s sim time, not the "
                        "first frame: the simulator started before its lockstep consumer was "
                        "connected" % stamps[0])
        steps = [b - a for a, b in zip(stamps, stamps[1:])]
        self.assertTrue(all(0.05 < step < 0.15 for step in steps),
                        "scans missed between %s" % stamps[:SCANS])
        del subs


if __name__ == "__main__":
    if "--listener" in sys.argv:
        rospy.init_node("early_listener")
        subs = subscribe_sensors(lambda _: None)
        rospy.spin()
    else:
        rospy.init_node("slow_consumer")
        rostest.rosrun("multilevel_mapping", "sim_lockstep_consumer", SimLockstepConsumer,
                       sys.argv)
