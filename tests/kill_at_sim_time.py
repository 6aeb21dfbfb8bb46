#!/usr/bin/python3
"""Kills a node with SIGKILL (a crash: no shutdown, no export) at given sim times.

  kill_at_sim_time.py <node name> <sim time [s]> [<sim time [s]> ...]

Watches /clock; at each time, asks the master for the node's process (its XML-RPC getPid) and
kills it, then waits for the node to be back (respawned) before the next time. Prints one line
per kill; exits 1 when a kill could not be done.
"""
import os
import signal
import sys
import time
import xmlrpc.client

import rosgraph
import rospy
from rosgraph_msgs.msg import Clock


def pid_of(node):
    master = rosgraph.Master("/kill_at_sim_time")
    try:
        uri = master.lookupNode(node)
    except rosgraph.MasterError:
        return None
    code, _, pid = xmlrpc.client.ServerProxy(uri).getPid("/kill_at_sim_time")
    return pid if code == 1 else None


def main():
    node = sys.argv[1]
    times = [float(t) for t in sys.argv[2:]]
    rospy.init_node("kill_at_sim_time", disable_signals=True)
    now = {"t": 0.0}
    rospy.Subscriber("/clock", Clock, lambda m: now.update(t=m.clock.to_sec()), queue_size=1)
    killed = set()
    for t in times:
        while now["t"] < t:
            time.sleep(0.001)
        pid = pid_of(node)
        if pid is None:
            print(f"kill_at_sim_time: {node} not found at {now['t']:.1f} s", flush=True)
            return 1
        os.kill(pid, signal.SIGKILL)
        killed.add(pid)
        print(f"kill_at_sim_time: killed {node} (pid {pid}) at sim time {now['t']:.1f} s", flush=True)
        deadline = time.monotonic() + 60.0
        while True:  # back under a new pid
            time.sleep(0.2)
            try:
                pid = pid_of(node)
            except (OSError, xmlrpc.client.Error):
                pid = None
            if pid is not None and pid not in killed:
                print(f"kill_at_sim_time: {node} is back (pid {pid})", flush=True)
                break
            if time.monotonic() > deadline:
                print(f"kill_at_sim_time: {node} did not come back within 60 s", flush=True)
                return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
