#!/usr/bin/python3
"""Plays a bag in lockstep with the pipeline: as fast as it goes, the same result on any machine.

`rosbag play -r 10` pushes messages at a fixed rate: on a loaded machine the nodes fall behind,
queues overflow and the replay maps something else than the live run did. This player publishes
the bag's messages in stamp order with /clock at their stamps, and before each message of a frame topic
(a robot's scan) waits until every acknowledgement topic (std_msgs/Header, the nodes'
frame_done) has acknowledged the previous frame, as the simulator's lockstep does. Latched topics
(/tf_static, initial poses) stay latched. It starts once every --ready-topics is advertised and
every topic it publishes is connected to each subscriber the master knows of, and exits after the
last message's acknowledgements.

  play_lockstep.py --bag run.bag --frame-topics /follower/scan \
      --acks /follower/frame_done /base_station/frame_done --ready-topics /base_station/frame_done
"""
import argparse
import sys
import time

import rosbag
import rosgraph
import rospy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header


class Acks:
    """The newest stamp each acknowledgement topic reported."""

    def __init__(self, topics):
        self.stamps = {topic: None for topic in topics}
        self.subs = [rospy.Subscriber(t, Header, self.on_ack, callback_args=t, queue_size=100)
                     for t in topics]

    def on_ack(self, msg, topic):
        stamp = msg.stamp.to_sec()
        if self.stamps[topic] is None or stamp > self.stamps[topic]:
            self.stamps[topic] = stamp

    def lagging(self, stamp_s):
        return [t for t, s in self.stamps.items() if s is None or s < stamp_s - 1e-9]

    def wait(self, stamp_s, timeout_s):
        """Waits until every topic acknowledged `stamp_s`; returns those that did not in time."""
        deadline = time.monotonic() + timeout_s
        while not rospy.is_shutdown():
            lagging = self.lagging(stamp_s)
            if not lagging or time.monotonic() > deadline:
                return lagging
            time.sleep(0.0005)
        return []


def latched_topics(bag):
    """Topics recorded from a latching publisher (rosbag keeps the connection header)."""
    return {c.topic for c in bag._get_connections() if c.header.get("latching") in ("1", b"1")}


def stamp_of(msg, t):
    """A message's header stamp, else the time the bag received it."""
    header = getattr(msg, "header", None)
    stamp = getattr(header, "stamp", None)
    return stamp if stamp is not None else t


def subscribers_by_topic():
    _, subscribers, _ = rosgraph.Master(rospy.get_name()).getSystemState()
    return {topic: nodes for topic, nodes in subscribers}


def wait_until_ready(publishers, ready_topics, timeout_s):
    """Every ready topic advertised and every publisher connected to each subscriber the master
    lists for its topic, the same for 0.5 s (a node subscribes to its topics one by one)."""
    deadline = time.monotonic() + timeout_s
    stable_since = None
    while not rospy.is_shutdown():
        advertised = {name for name, _ in rospy.get_published_topics()}
        waiting = [t for t in ready_topics if t not in advertised]
        listed = subscribers_by_topic()
        for topic, pub in publishers.items():
            wanted = len([n for n in listed.get(topic, []) if n != rospy.get_name()])
            if pub.get_num_connections() < max(wanted, 1):
                waiting.append("subscribers of " + topic)
        now = time.monotonic()
        if not waiting:
            stable_since = stable_since or now
            if now - stable_since >= 0.5:
                return
        else:
            stable_since = None
        if now > deadline:
            rospy.logwarn("play_lockstep: still waiting for %s after %.0f s: playing anyway",
                          ", ".join(waiting), timeout_s)
            return
        time.sleep(0.05)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--bag", required=True)
    parser.add_argument("--frame-topics", nargs="+", required=True,
                        help="topics whose messages are frames: each waits for the acks of the one before")
    parser.add_argument("--acks", nargs="+", required=True, help="std_msgs/Header topics to wait on")
    parser.add_argument("--ready-topics", nargs="*", default=[],
                        help="topics that must be advertised before the first message")
    parser.add_argument("--ready-timeout-s", type=float, default=60.0)
    parser.add_argument("--ack-timeout-s", type=float, default=10.0,
                        help="wall time to wait for one frame's acks before going on, with a warning")
    args = parser.parse_args(rospy.myargv(sys.argv)[1:])
    rospy.init_node("play_lockstep", disable_signals=True)
    try:
        bag = rosbag.Bag(args.bag)
    except (OSError, rosbag.ROSBagException) as e:
        rospy.logfatal("play_lockstep: cannot read the bag %s: %s", args.bag, e)
        sys.exit(1)
    with bag:
        latched = latched_topics(bag)
        info = bag.get_type_and_topic_info().topics
        missing = [t for t in args.frame_topics if t not in info]
        if missing:
            rospy.logfatal("play_lockstep: %s holds no %s", args.bag, ", ".join(missing))
            sys.exit(1)
        clock = rospy.Publisher("/clock", Clock, queue_size=10)
        # In stamp order, not in the order the recorder happened to receive them: a frame's
        # odometry may reach the bag after the next scan, and the scan before it would wait for
        # it. Each latched topic's first message goes out first, as a latching publisher would
        # hand it to a node that connects.
        messages = sorted(((stamp_of(msg, t), i, topic, msg, t)
                           for i, (topic, msg, t) in enumerate(bag.read_messages())),
                          key=lambda m: (m[0], m[1]))
        # A publisher per topic, of the message class the bag carries the definition of.
        publishers = {}
        for _, _, topic, msg, _ in messages:
            if topic not in publishers:
                publishers[topic] = rospy.Publisher(topic, type(msg), queue_size=1000,
                                                    latch=topic in latched)
        first_latched = {}
        for _, i, topic, msg, _ in messages:
            if topic in latched and topic not in first_latched:
                first_latched[topic] = i
                publishers[topic].publish(msg)
        acks = Acks(args.acks)
        wait_until_ready(publishers, args.ready_topics, args.ready_timeout_s)
        frames = 0
        previous_frame_s = None
        last_clock_s = None
        started = time.monotonic()
        for stamp, i, topic, msg, _ in messages:
            if rospy.is_shutdown():
                break
            if first_latched.get(topic) == i:
                continue  # already out
            if topic in args.frame_topics:
                if previous_frame_s is not None:
                    lagging = acks.wait(previous_frame_s, args.ack_timeout_s)
                    if lagging:
                        rospy.logwarn("play_lockstep: no ack of the frame at %.3f s on %s within "
                                      "%.0f s: going on", previous_frame_s, ", ".join(lagging),
                                      args.ack_timeout_s)
                previous_frame_s = stamp.to_sec()
                frames += 1
            if last_clock_s is None or stamp.to_sec() > last_clock_s:
                last_clock_s = stamp.to_sec()
                clock.publish(Clock(clock=stamp))
            publishers[topic].publish(msg)
        if previous_frame_s is not None:
            lagging = acks.wait(previous_frame_s, args.ack_timeout_s)
            if lagging:
                rospy.logwarn("play_lockstep: no ack of the last frame on %s", ", ".join(lagging))
        rospy.loginfo("play_lockstep: %d frames of %s played in %.1f s", frames, args.bag,
                      time.monotonic() - started)
        # The nodes may still read latched topics and /clock while they finish.
        while not rospy.is_shutdown():
            time.sleep(0.5)


if __name__ == "__main__":
    try:
        main()
    except KeyboardInterrupt:  # roslaunch stopping the run
        pass
