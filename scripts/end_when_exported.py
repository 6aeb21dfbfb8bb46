#!/usr/bin/python3
"""Ends the launch once the base station has exported the finished run.

The base station restarts after a crash (respawn) and resumes from its checkpoint, so it cannot
also be the node whose end ends the launch (roslaunch allows respawn or required, not both).
This node is the required one: it waits for the base station's latched ~run_exported message
and exits.

  end_when_exported.py [_topic:=/base_station/run_exported]
"""
import rospy
from std_msgs.msg import String


def main():
    rospy.init_node("end_when_exported")
    topic = rospy.get_param("~topic", "/base_station/run_exported")
    message = rospy.wait_for_message(topic, String)
    rospy.loginfo("end_when_exported: run exported to %s: ending the launch", message.data)


if __name__ == "__main__":
    try:
        main()
    except rospy.ROSInterruptException:
        pass
