#!/usr/bin/python3
"""rostest node: the base station moves /leader/ramp_goal from leader/map into follower/map.

The leader's map starts at (2, 3) facing +x in `map`, the follower's at (5, 1) facing +y. A
goal at (1, 0) heading +x in leader/map is (3, 3) heading +x in map, so (2, 2) heading -y in
follower/map. A goal in another frame is dropped with a warning, and a goal sent before the
start poses are known waits for them.
"""
import math
import sys
import time
import unittest

import rospy
import rostest
from feed_helpers import wait_for
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, Quaternion
from rosgraph_msgs.msg import Log


def yaw_quaternion(yaw):
    return Quaternion(0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def yaw_of(q):
    return 2.0 * math.atan2(q.z, q.w)


class RampGoalRelay(unittest.TestCase):
    def setUp(self):
        self.goals, self.warnings = [], []
        rospy.Subscriber("/follower/ramp_goal", PoseStamped, self.goals.append)
        rospy.Subscriber("/rosout", Log, lambda m: m.level >= Log.WARN and self.warnings.append(m.msg))
        self.leader_goal = rospy.Publisher("/leader/ramp_goal", PoseStamped, queue_size=10, latch=True)
        self.starts = {r: rospy.Publisher("/%s/initial_pose" % r, PoseWithCovarianceStamped,
                                          queue_size=1, latch=True) for r in ("leader", "follower")}

    def wait_for(self, condition, what, timeout_s=20.0):
        wait_for(self, condition, what, timeout_s, poll_s=0.05)

    def goal(self, frame, x, y, yaw):
        msg = PoseStamped()
        msg.header.frame_id = frame
        msg.pose.position.x, msg.pose.position.y = x, y
        msg.pose.orientation = yaw_quaternion(yaw)
        return msg

    def test_goal_is_moved_into_the_followers_map(self):
        self.wait_for(lambda: self.leader_goal.get_num_connections() > 0 and
                      all(p.get_num_connections() > 0 for p in self.starts.values()),
                      "base_station to subscribe", 30.0)
        self.leader_goal.publish(self.goal("odom", 1.0, 0.0, 0.0))
        self.wait_for(lambda: any("in frame 'odom' dropped" in w for w in self.warnings),
                      "the warning about the goal in frame odom")
        self.leader_goal.publish(self.goal("leader/map", 1.0, 0.0, 0.0))
        time.sleep(1.0)
        self.assertEqual(self.goals, [], "relayed before the start poses were known")
        for robot, (x, y, yaw) in (("leader", (2.0, 3.0, 0.0)), ("follower", (5.0, 1.0, math.pi / 2))):
            start = PoseWithCovarianceStamped()
            start.header.frame_id = "map"
            start.pose.pose.position.x, start.pose.pose.position.y = x, y
            start.pose.pose.orientation = yaw_quaternion(yaw)
            self.starts[robot].publish(start)
        self.wait_for(lambda: len(self.goals) > 0, "the follower's goal")
        goal = self.goals[0]
        self.assertEqual(goal.header.frame_id, "follower/map")
        self.assertAlmostEqual(goal.pose.position.x, 2.0, places=6)
        self.assertAlmostEqual(goal.pose.position.y, 2.0, places=6)
        self.assertAlmostEqual(yaw_of(goal.pose.orientation), -math.pi / 2, places=6)
        time.sleep(0.5)
        self.assertEqual(len(self.goals), 1, "the goal in frame odom was relayed too")


if __name__ == "__main__":
    rospy.init_node("ramp_goal_relay_check")
    rostest.rosrun("multilevel_mapping", "ramp_goal_relay", RampGoalRelay, sys.argv)
