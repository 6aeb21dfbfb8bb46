#!/usr/bin/python3
"""Starts `rosbag play` once the nodes that must hear the bag from its first message are up.

A bag played at once loses the first messages to nodes still connecting: not only to the bag's
own topics (rosbag play --wait-for-subscribers covers those) but between the nodes (the base
station hears the follower's poses). Each node in the pipeline says it is ready by advertising
a topic; this waits for every topic named in --ready-topics, then replaces itself with
`rosbag play <the rest of the arguments>`.

  play_when_ready.py --ready-topics /base_station/frame_done -- --clock -r 10 run.bag
"""
import argparse
import os
import sys
import time

import rospy


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--ready-topics", nargs="+", required=True)
    parser.add_argument("--timeout-s", type=float, default=60.0)
    args, play_args = parser.parse_known_args(rospy.myargv(sys.argv)[1:])
    play_args = [a for a in play_args if a != "--"]
    rospy.init_node("play_when_ready", anonymous=True, disable_signals=True)
    deadline = time.monotonic() + args.timeout_s
    while True:
        advertised = {name for name, _ in rospy.get_published_topics()}
        waiting = [t for t in args.ready_topics if t not in advertised]
        if not waiting:
            break
        if time.monotonic() > deadline:
            rospy.logwarn("play_when_ready: %s not advertised after %.0f s: playing anyway",
                          ", ".join(waiting), args.timeout_s)
            break
        time.sleep(0.1)
    rospy.signal_shutdown("handing over to rosbag play")
    os.execvp("rosbag", ["rosbag", "play"] + play_args)


if __name__ == "__main__":
    main()
