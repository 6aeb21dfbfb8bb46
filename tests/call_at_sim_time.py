#!/usr/bin/python3
"""Calls a std_srvs/Trigger service once the sim time reaches `at_s`, and logs the answer.

For rostests that need an event at a given moment of a run, e.g. the base station's
`/<robot>/global_localization` mid-run (kidnap_rooms.test). Parameters: `service` (name),
`at_s` (sim time [s]), `wait_s` (wall time to wait for the service once due, default 30).
A service that is not there in time, or answers success: false, is an error in the log and a
non-zero exit, so the test that relies on it fails on its missing event rather than on a guess.
"""
import sys
import time

import rospy
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger


def main():
    rospy.init_node("call_at_sim_time")
    service = rospy.get_param("~service")
    at_s = float(rospy.get_param("~at_s"))
    wait_s = float(rospy.get_param("~wait_s", 30.0))
    # /clock itself rather than rospy's time: a node started beside roslaunch may come up before
    # /use_sim_time is set.
    now = {"t": 0.0}
    rospy.Subscriber("/clock", Clock, lambda m: now.update(t=m.clock.to_sec()), queue_size=1)
    while not rospy.is_shutdown() and now["t"] < at_s:
        time.sleep(0.001)
    if rospy.is_shutdown():
        return 0
    try:
        rospy.wait_for_service(service, timeout=wait_s)
        answer = rospy.ServiceProxy(service, Trigger)()
    except (rospy.ROSException, rospy.ServiceException) as error:
        rospy.logerr("call_at_sim_time: %s at %.1f s failed: %s", service, at_s, error)
        return 1
    if not answer.success:
        rospy.logerr("call_at_sim_time: %s refused: %s", service, answer.message)
        return 1
    rospy.loginfo("call_at_sim_time: %s called at sim time %.2f s: %s", service, now["t"],
                  answer.message)
    return 0


if __name__ == "__main__":
    sys.exit(main())
