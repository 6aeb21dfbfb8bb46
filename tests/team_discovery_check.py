#!/usr/bin/python3
"""rostest node: the base station discovers robots on /team/members and keeps them on restart.

The base station starts with no robots. leader_1 and f1 announce themselves, as do two bad
announcements (a robot name with a leading slash, a role that is neither leader nor follower),
which must be ignored. leader_1's first ramp goes to f1; f2 joins and gets the second. A pose at
sim time 20 s makes the base station merge and write its checkpoint; f3 joins after it, so only
the journal holds f3. The base station is then killed (SIGKILL) and respawns: it must know
leader_1, f1 and f2 from its checkpoint, f3 from its journal, and that f1 and f2 have one ramp
each, so leader_1's third ramp goes to f3. Had it forgotten the team, the third ramp would go to
nobody (no follower) or to f1 (the first by name).
"""
import math
import os
import signal
import sys
import time
import unittest
import xmlrpc.client

import rosgraph
import rospy
import rostest
from feed_helpers import from_map, to_map, wait_for, yaw_quaternion
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from multilevel_mapping.msg import TeamMember

BASE_STATION = "/base_station"
# Each robot's map origin in `map`: x, y, yaw.
STARTS = {"leader_1": (2.0, 3.0, 0.0), "f1": (5.0, 1.0, math.pi / 2), "f2": (0.0, 0.0, 0.0),
          "f3": (-4.0, 2.0, math.pi)}
RAMPS = {"R1": (6.0, 9.5), "R2": (30.0, 7.0), "R3": (9.0, 18.0)}


def pid_of(node):
    try:
        uri = rosgraph.Master("/team_discovery_check").lookupNode(node)
        code, _, pid = xmlrpc.client.ServerProxy(uri).getPid("/team_discovery_check")
    except (rosgraph.MasterError, OSError, xmlrpc.client.Error):
        return None
    return pid if code == 1 else None


def subscribers_of(topic):
    _, subscribers, _ = rosgraph.Master("/team_discovery_check").getSystemState()
    for name, nodes in subscribers:
        if name == topic:
            return nodes
    return []


class TeamDiscovery(unittest.TestCase):
    def setUp(self):
        self.goals = {f: [] for f in ("f1", "f2", "f3")}
        for follower, goals in self.goals.items():
            rospy.Subscriber("/%s/ramp_goal" % follower, PoseStamped, goals.append)
        # Not latched: the respawned base station cannot hear the announcements again.
        self.members = rospy.Publisher("/team/members", TeamMember, queue_size=10)
        self.leader_goal = rospy.Publisher("/leader_1/ramp_goal", PoseStamped, queue_size=10, latch=True)
        self.f1_pose = rospy.Publisher("/f1/pose", PoseStamped, queue_size=10)
        self.starts = {r: rospy.Publisher("/%s/initial_pose" % r, PoseWithCovarianceStamped,
                                          queue_size=1, latch=True) for r in STARTS}

    def wait_for(self, condition, what, timeout_s=20.0):
        wait_for(self, condition, what, timeout_s, poll_s=0.05)

    def announce(self, robot, role):
        self.members.publish(TeamMember(robot=robot, role=role, linked=False, node="/team_discovery_check"))

    def start(self, robot):
        x, y, yaw = STARTS[robot]
        msg = PoseWithCovarianceStamped()
        msg.header.frame_id = "map"
        msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
        msg.pose.pose.orientation = yaw_quaternion(yaw)
        self.starts[robot].publish(msg)

    def joined(self, robot):
        """The base station subscribes to the robot's pose (whether it is placed or not)."""
        return BASE_STATION in subscribers_of("/%s/pose" % robot)

    def report(self, ramp, stamp_s):
        x, y = from_map(STARTS["leader_1"], *RAMPS[ramp])
        msg = PoseStamped()
        msg.header.frame_id = "leader_1/map"
        msg.header.stamp = rospy.Time.from_sec(stamp_s)
        msg.pose.position.x, msg.pose.position.y = x, y
        msg.pose.orientation = yaw_quaternion(0.0)
        self.leader_goal.publish(msg)

    def expect_goal(self, follower, ramp):
        self.wait_for(lambda: self.goals[follower], "%s at %s" % (ramp, follower))
        goal = self.goals[follower][-1]
        self.assertEqual(goal.header.frame_id, follower + "/map")
        got = to_map(STARTS[follower], goal.pose.position.x, goal.pose.position.y)
        for axis in (0, 1):
            self.assertAlmostEqual(got[axis], RAMPS[ramp][axis], places=6,
                                   msg="%s got %s, not %s" % (follower, got, ramp))

    def test_robots_join_and_stay_across_a_restart(self):
        self.wait_for(lambda: self.members.get_num_connections() > 0, "base_station on /team/members", 30.0)
        for robot in STARTS:
            self.start(robot)
        self.announce("/bad", TeamMember.FOLLOWER)
        self.announce("x1", "driver")
        self.announce("leader_1", TeamMember.LEADER)
        self.announce("f1", TeamMember.FOLLOWER)
        self.wait_for(lambda: self.joined("leader_1") and self.joined("f1"), "leader_1 and f1 to join")
        self.assertNotIn(BASE_STATION, subscribers_of("/x1/pose"), "x1 (role 'driver') was taken in")
        self.assertNotIn(BASE_STATION, subscribers_of("/bad/pose"), "'/bad' was taken in")
        self.assertIn(BASE_STATION, subscribers_of("/leader_1/ramp_goal"), "leader_1 not taken as a leader")
        self.assertNotIn(BASE_STATION, subscribers_of("/f1/ramp_goal"), "f1 taken as a leader")
        self.wait_for(lambda: self.leader_goal.get_num_connections() > 0, "the leader's goals heard")

        self.report("R1", 10.0)
        self.expect_goal("f1", "R1")
        self.announce("f2", TeamMember.FOLLOWER)
        self.wait_for(lambda: self.joined("f2") and self.starts["f2"].get_num_connections() > 0,
                      "f2 to join")
        time.sleep(0.5)  # its latched start pose taken: f2 is placed, a ramp may go to it
        self.report("R2", 12.0)
        self.expect_goal("f2", "R2")

        checkpoint = "/tmp/mlm_team_discovery/checkpoint/base_station.ckpt"
        written = os.path.getmtime(checkpoint) if os.path.exists(checkpoint) else 0.0
        self.wait_for(lambda: self.f1_pose.get_num_connections() > 0, "f1's pose heard")
        pose = PoseStamped()
        pose.header.frame_id = "f1/map"
        pose.header.stamp = rospy.Time.from_sec(20.0)
        pose.pose.orientation.w = 1.0
        self.f1_pose.publish(pose)
        self.wait_for(lambda: os.path.exists(checkpoint) and os.path.getmtime(checkpoint) > written,
                      "a checkpoint after the merge at 20 s")
        self.announce("f3", TeamMember.FOLLOWER)
        self.wait_for(lambda: self.joined("f3") and self.starts["f3"].get_num_connections() > 0,
                      "f3 to join")
        time.sleep(0.5)  # its start pose taken (and journaled, as the announcement was)

        pid = pid_of(BASE_STATION)
        self.assertIsNotNone(pid, "base_station's pid")
        os.kill(pid, signal.SIGKILL)
        self.wait_for(lambda: pid_of(BASE_STATION) not in (None, pid), "base_station to respawn", 30.0)
        self.wait_for(lambda: all(self.joined(r) for r in STARTS), "every robot known again", 30.0)
        time.sleep(1.0)  # the latched starts and R2 heard again; R2 must not be sent again
        self.report("R3", 14.0)
        self.expect_goal("f3", "R3")
        time.sleep(1.0)
        counts = {f: len(g) for f, g in self.goals.items()}
        self.assertEqual(counts, {"f1": 1, "f2": 1, "f3": 1}, "goals per follower: %s" % counts)


if __name__ == "__main__":
    rospy.init_node("team_discovery_check")
    rostest.rosrun("multilevel_mapping", "team_discovery", TeamDiscovery, sys.argv)
