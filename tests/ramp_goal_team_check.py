#!/usr/bin/python3
"""rostest node: with two leaders and three followers, each ramp goes to one follower.

The robots' maps all start at known poses in `map`. leader_1 reports ramps R1 and R3, leader_2
reports R1 again (0.4 m off, as its own placement and detection would see it) and R2. Each of
the three ramps must reach exactly one follower, a different one each (the one sent the fewest
so far, f1 first), in that follower's map frame; R1 from leader_2 reaches nobody.
"""
import math
import sys
import unittest

import rospy
import rostest
from feed_helpers import from_map, to_map, wait_for, yaw_quaternion
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped

LEADERS = ("leader_1", "leader_2")
FOLLOWERS = ("f1", "f2", "f3")
# Each robot's map origin in `map`: x, y, yaw.
STARTS = {"leader_1": (2.0, 3.0, 0.0), "leader_2": (10.0, 0.0, math.pi / 2),
          "f1": (5.0, 1.0, math.pi / 2), "f2": (0.0, 0.0, 0.0), "f3": (-4.0, 2.0, math.pi)}


class RampGoalTeam(unittest.TestCase):
    def setUp(self):
        self.goals = {f: [] for f in FOLLOWERS}
        for follower in FOLLOWERS:
            rospy.Subscriber("/%s/ramp_goal" % follower, PoseStamped, self.goals[follower].append)
        self.leader_goal = {l: rospy.Publisher("/%s/ramp_goal" % l, PoseStamped, queue_size=10)
                            for l in LEADERS}
        self.starts = {r: rospy.Publisher("/%s/initial_pose" % r, PoseWithCovarianceStamped,
                                          queue_size=1, latch=True) for r in STARTS}

    def wait_for(self, condition, what, timeout_s=20.0):
        wait_for(self, condition, what, timeout_s, poll_s=0.05)

    def report(self, leader, ramp_in_map, stamp_s):
        x, y = from_map(STARTS[leader], *ramp_in_map)
        msg = PoseStamped()
        msg.header.frame_id = leader + "/map"
        msg.header.stamp = rospy.Time.from_sec(stamp_s)
        msg.pose.position.x, msg.pose.position.y = x, y
        msg.pose.orientation = yaw_quaternion(0.0)
        self.leader_goal[leader].publish(msg)

    def received(self):
        """(follower, ramp position in map) of every goal received so far."""
        out = []
        for follower, goals in self.goals.items():
            for goal in goals:
                self.assertEqual(goal.header.frame_id, follower + "/map")
                out.append((follower, to_map(STARTS[follower], goal.pose.position.x, goal.pose.position.y)))
        return out

    def test_each_ramp_goes_to_one_follower(self):
        self.wait_for(lambda: all(p.get_num_connections() > 0 for p in self.leader_goal.values()) and
                      all(p.get_num_connections() > 0 for p in self.starts.values()),
                      "base_station to subscribe", 30.0)
        for robot, (x, y, yaw) in STARTS.items():
            start = PoseWithCovarianceStamped()
            start.header.frame_id = "map"
            start.pose.pose.position.x, start.pose.pose.position.y = x, y
            start.pose.pose.orientation = yaw_quaternion(yaw)
            self.starts[robot].publish(start)
        ramps = {"R1": (6.0, 9.5), "R2": (30.0, 7.0), "R3": (9.0, 18.0)}
        self.report("leader_1", ramps["R1"], 10.0)
        self.wait_for(lambda: len(self.received()) == 1, "R1 at a follower")
        self.report("leader_2", (ramps["R1"][0] + 0.3, ramps["R1"][1] - 0.25), 12.0)
        self.report("leader_2", ramps["R2"], 13.0)
        self.wait_for(lambda: len(self.received()) == 2, "R2 at a follower")
        self.report("leader_1", ramps["R3"], 14.0)
        self.wait_for(lambda: len(self.received()) == 3, "R3 at a follower")
        rospy.sleep(1.0)
        got = self.received()
        self.assertEqual(len(got), 3, "a ramp went to two followers: %s" % got)
        by_follower = {follower: position for follower, position in got}
        self.assertEqual(sorted(by_follower), list(FOLLOWERS), "a follower got two ramps: %s" % got)
        for follower, name in (("f1", "R1"), ("f2", "R2"), ("f3", "R3")):
            for axis in (0, 1):
                self.assertAlmostEqual(by_follower[follower][axis], ramps[name][axis], places=6,
                                       msg="%s got %s, not %s" % (follower, by_follower[follower], name))


if __name__ == "__main__":
    rospy.init_node("ramp_goal_team_check")
    rostest.rosrun("multilevel_mapping", "ramp_goal_team", RampGoalTeam, sys.argv)
