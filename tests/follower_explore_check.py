#!/usr/bin/python3
"""rostest node: the follower explores a world by itself and maps its floor.

Reference: the free floor of level 0 in the world file, on a 5 cm raster in the world frame:
inside the level's outline, at least `obstacle_margin_m` from every wall, box and pillar, and
connected to the robot's start (a flood fill: the floor the robot can reach). Coverage: the
share of those cells that the follower's level-0 grid (`/<robot>/level_grid`, in its map frame,
whose origin is the robot's start pose in the world) holds as free. Passes once a grid stamped
before `max_sim_time_s` has coverage >= `min_coverage` and (`require_exploration_done`) the
navigator has reported "exploration done" and the robot's ground truth then stood still for
`still_s`; fails when the simulator ends or that sim time or `timeout_s` of wall time passes
first. The check shares no code with the follower or the simulator. From 5 s of sim time,
once the simulator is connected to it, it also sends one NaN cmd_vel (`nan_cmd_vel`): the
simulator must warn, ignore it and run on.
"""
import collections
import math
import sys
import time
import unittest

import numpy as np
import rospy
import rostest
import yaml
from geometry_msgs.msg import Twist, Vector3
from multilevel_mapping.msg import LevelGrid, SimStatus
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Log
from std_msgs.msg import String

FREE_BELOW = 19.6  # map_server's free_thresh 0.196, in the message's 0..100


def point_in_polygon(xs, ys, polygon):
    """Even-odd rule for arrays of points."""
    inside = np.zeros(xs.shape, dtype=bool)
    n = len(polygon)
    for i in range(n):
        (x1, y1), (x2, y2) = polygon[i], polygon[(i + 1) % n]
        crosses = (y1 > ys) != (y2 > ys)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_at = x1 + (ys - y1) * (x2 - x1) / (y2 - y1)
        inside ^= crosses & (xs < x_at)
    return inside


def segment_distance(xs, ys, a, b):
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    length2 = dx * dx + dy * dy
    t = np.clip(((xs - ax) * dx + (ys - ay) * dy) / length2, 0.0, 1.0) if length2 > 0 else 0.0
    return np.hypot(xs - (ax + t * dx), ys - (ay + t * dy))


def box_distance(xs, ys, box):
    """Distance from the points to a (rotated) box footprint, 0 inside."""
    cx, cy = box["center"]
    yaw = box.get("yaw_rad", 0.0)
    c, s = math.cos(yaw), math.sin(yaw)
    u = (xs - cx) * c + (ys - cy) * s
    v = -(xs - cx) * s + (ys - cy) * c
    du = np.maximum(np.abs(u) - 0.5 * box["size"][0], 0.0)
    dv = np.maximum(np.abs(v) - 0.5 * box["size"][1], 0.0)
    return np.hypot(du, dv)


class ReachableFloor:
    """The free floor of one level connected to the start, as cell centres in the world frame."""

    def __init__(self, world, level_id, start_xy, resolution_m, margin_m):
        level = next(l for l in world["levels"] if l["id"] == level_id)
        outline = level["outline"]
        x0, y0 = np.min(outline, axis=0)
        x1, y1 = np.max(outline, axis=0)
        cols = int(math.ceil((x1 - x0) / resolution_m))
        rows = int(math.ceil((y1 - y0) / resolution_m))
        xs, ys = np.meshgrid(x0 + (np.arange(cols) + 0.5) * resolution_m,
                             y0 + (np.arange(rows) + 0.5) * resolution_m)
        free = point_in_polygon(xs, ys, outline)
        for wall in world.get("walls", []):
            if wall.get("level", 0) != level_id:
                continue
            half = 0.5 * wall.get("thickness_m", 0.1)
            points = wall["points"]
            for a, b in zip(points[:-1], points[1:]):
                free &= segment_distance(xs, ys, a, b) > half + margin_m
        for box in world.get("boxes", []):
            if box.get("level", 0) == level_id:
                free &= box_distance(xs, ys, box) > margin_m
        for pillar in world.get("pillars", []):
            if pillar.get("level", 0) == level_id:
                px, py = pillar["center"]
                free &= np.hypot(xs - px, ys - py) > pillar["radius_m"] + margin_m
        start = (int((start_xy[1] - y0) / resolution_m), int((start_xy[0] - x0) / resolution_m))
        reached = self._flood(free, start)
        self.xs, self.ys = xs[reached], ys[reached]
        self.area_m2 = reached.sum() * resolution_m ** 2

    @staticmethod
    def _flood(free, start):
        reached = np.zeros(free.shape, dtype=bool)
        if not free[start]:
            raise ValueError("the robot's start %s is not on free floor" % (start,))
        rows, cols = free.shape
        queue = collections.deque([start])
        reached[start] = True
        while queue:
            r, c = queue.popleft()
            for nr, nc in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
                if 0 <= nr < rows and 0 <= nc < cols and free[nr, nc] and not reached[nr, nc]:
                    reached[nr, nc] = True
                    queue.append((nr, nc))
        return reached


def grid_values_at(msg, xs_in_map, ys_in_map):
    """Occupancy values (-1 unknown, 0..100) of the grid at points of its frame (-1 outside)."""
    info = msg.grid.info
    q = info.origin.orientation
    yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dy = xs_in_map - info.origin.position.x, ys_in_map - info.origin.position.y
    cols = np.floor((c * dx + s * dy) / info.resolution).astype(np.int64)
    rows = np.floor((-s * dx + c * dy) / info.resolution).astype(np.int64)
    inside = (cols >= 0) & (rows >= 0) & (cols < info.width) & (rows < info.height)
    data = np.asarray(msg.grid.data, dtype=np.int16)
    values = np.full(xs_in_map.shape, -1, dtype=np.int16)
    values[inside] = data[rows[inside] * info.width + cols[inside]]
    return values


class FollowerExplores(unittest.TestCase):
    def test_follower_maps_the_reachable_floor(self):
        robot = rospy.get_param("~robot", "follower")
        world_file = rospy.get_param("~world_file")
        min_coverage = rospy.get_param("~min_coverage", 0.9)
        max_sim_time_s = rospy.get_param("~max_sim_time_s", 240.0)
        timeout_s = rospy.get_param("~timeout_s", 120.0)
        margin_m = rospy.get_param("~obstacle_margin_m", 0.1)
        # Also wait for the navigator to report the end of exploration, and for the robot to
        # stand still (< still_tolerance_m) for still_s of sim time after it.
        require_done = rospy.get_param("~require_exploration_done", True)
        still_s = rospy.get_param("~still_s", 5.0)
        still_tolerance_m = rospy.get_param("~still_tolerance_m", 0.02)
        drive_robot_gets_nan = rospy.get_param("~nan_cmd_vel", True)
        with open(world_file) as f:
            world = yaml.safe_load(f)
        spec = next(r for r in world["robots"] if r["name"] == robot)
        start_x, start_y, start_yaw = spec["start"]
        floor = ReachableFloor(world, spec.get("start_level", 0), (start_x, start_y), 0.05,
                               margin_m)
        # The follower's map frame is its pose at the first scan: the start pose in the world.
        c, s = math.cos(start_yaw), math.sin(start_yaw)
        xs_in_map = c * (floor.xs - start_x) + s * (floor.ys - start_y)
        ys_in_map = -s * (floor.xs - start_x) + c * (floor.ys - start_y)

        state = {"coverage": 0.0, "known": 0.0, "stamp_s": 0.0, "sim_done": False,
                 "sim_time_s": 0.0, "covered_at_s": None, "navigation": [], "done_at_s": None,
                 "still_since": None, "stood_still": False, "nan_sent": False,
                 "nan_warned": False}
        nan_cmd = rospy.Publisher("/%s/cmd_vel" % robot, Twist, queue_size=1)

        def on_grid(msg):
            if msg.level_id != 0:
                return
            values = grid_values_at(msg, xs_in_map, ys_in_map)
            state["coverage"] = float(np.mean((values >= 0) & (values < FREE_BELOW)))
            state["known"] = float(np.mean(values >= 0))
            state["stamp_s"] = msg.header.stamp.to_sec()
            if (state["covered_at_s"] is None and state["coverage"] >= min_coverage and
                    state["stamp_s"] <= max_sim_time_s):
                state["covered_at_s"] = state["stamp_s"]

        def on_status(msg):
            state["sim_done"] = state["sim_done"] or msg.done
            state["sim_time_s"] = msg.header.stamp.to_sec()
            # Once the simulator hears our publisher: a message sent before that is lost.
            if (state["sim_time_s"] > 5.0 and not state["nan_sent"] and
                    nan_cmd.get_num_connections() > 0):
                # A broken teleop's NaN command: the simulator ignores it and drives on.
                state["nan_sent"] = True
                nan_cmd.publish(Twist(linear=Vector3(float("nan"), 0, 0)))

        def on_log(msg):
            if msg.level >= Log.WARN and "cmd_vel" in msg.msg and "is not finite" in msg.msg:
                state["nan_warned"] = True

        def on_navigation(msg):
            now = rospy.get_time()
            state["navigation"].append((now, msg.data))
            done = msg.data == "exploration done"
            state["done_at_s"] = now if done else None
            state["still_since"] = None

        def on_truth(msg):
            if state["done_at_s"] is None or state["stood_still"]:
                return
            t = msg.header.stamp.to_sec()
            p = (msg.pose.pose.position.x, msg.pose.pose.position.y)
            if t < state["done_at_s"] + 0.5:  # the last command may still be in flight
                return
            if state["still_since"] is None:
                state["still_since"] = (t, p)
                return
            t0, p0 = state["still_since"]
            if math.hypot(p[0] - p0[0], p[1] - p0[1]) > still_tolerance_m:
                state["still_since"] = (t, p)
            elif t - t0 >= still_s:
                state["stood_still"] = True

        rospy.Subscriber("/%s/level_grid" % robot, LevelGrid, on_grid, queue_size=1)
        rospy.Subscriber("/sim/status", SimStatus, on_status, queue_size=10)
        rospy.Subscriber("/rosout", Log, on_log, queue_size=100)
        rospy.Subscriber("/%s/navigation_state" % robot, String, on_navigation, queue_size=100)
        rospy.Subscriber("/%s/ground_truth" % robot, Odometry, on_truth, queue_size=1000)

        def passed():
            return (state["covered_at_s"] is not None and (not require_done or state["stood_still"])
                    and (not drive_robot_gets_nan or state["nan_warned"]))

        wall_start = time.time()
        while not rospy.is_shutdown() and not passed() and not state["sim_done"]:
            if time.time() - wall_start > timeout_s or state["sim_time_s"] > max_sim_time_s:
                break
            time.sleep(0.05)
        history = ", ".join("%.1f s %s" % entry for entry in state["navigation"])
        summary = ("coverage %.1f %% of %.1f m^2 reachable floor (known %.1f %%) at %.1f s sim "
                   "time, %s 90 %% at %s s; %.1f s wall; navigation: %s; stood still after "
                   "exploration done: %s" % (
                       100 * state["coverage"], floor.area_m2, 100 * state["known"],
                       state["stamp_s"], "reached" if state["covered_at_s"] else "did not reach",
                       state["covered_at_s"], time.time() - wall_start, history,
                       state["stood_still"]))
        rospy.loginfo("follower_explore: %s", summary)
        self.assertIsNotNone(state["covered_at_s"], "below %.0f %% by %.0f s sim time: %s" % (
            100 * min_coverage, max_sim_time_s, summary))
        if drive_robot_gets_nan:
            self.assertTrue(state["nan_sent"], "the simulator never subscribed to our cmd_vel: "
                            "no NaN command sent: %s" % summary)
            self.assertTrue(state["nan_warned"], "no warning for a NaN cmd_vel: %s" % summary)
        if require_done:
            self.assertTrue(state["stood_still"], "exploration not reported done, or the robot "
                            "kept moving after it, by %.0f s sim time: %s" % (max_sim_time_s,
                                                                              summary))


if __name__ == "__main__":
    rospy.init_node("follower_explore_check")
    rostest.rosrun("multilevel_mapping", "follower_explore_check", FollowerExplores, sys.argv)
