<!-- The simulator: owns /clock, drives the world's robots and publishes their sensors. -->
<launch>
  <arg name="world" default="two_level_ramp"/>
  <arg name="world_file" default="$(find multilevel_mapping)/sim/worlds/$(arg world).yaml"/>
  <arg name="seed" default="1"/>
  <arg name="lockstep" default="true"/>
  <arg name="realtime_factor" default="0.0"/>
  <!-- Sim topics that need a subscriber before the first frame, e.g. "[/follower/ground_truth]" -->
  <arg name="wait_for_topics" default="[]"/>
  <!-- Nodes that must be connected to every sim topic they subscribe to before the first frame,
       e.g. "[/recorder]" -->
  <arg name="wait_for_nodes" default="[]"/>
  <!-- Acknowledgement topics lockstep waits on; [] means /<robot>/frame_done of every robot -->
  <arg name="lockstep_acks" default="[]"/>
  <!-- Robots whose link to the base station the sim relays through the world's link model -->
  <arg name="link_robots" default="[]"/>
  <arg name="config" default="$(find multilevel_mapping)/config/sim.yaml"/>
  <param name="/use_sim_time" value="true"/>
  <node pkg="multilevel_mapping" type="sim_node" name="sim" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <param name="world_file" value="$(arg world_file)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="lockstep" value="$(arg lockstep)"/>
    <param name="realtime_factor" value="$(arg realtime_factor)"/>
    <rosparam param="wait_for_topics" subst_value="true">$(arg wait_for_topics)</rosparam>
    <rosparam param="wait_for_nodes" subst_value="true">$(arg wait_for_nodes)</rosparam>
    <rosparam param="lockstep_acks" subst_value="true">$(arg lockstep_acks)</rosparam>
    <rosparam param="link_robots" subst_value="true">$(arg link_robots)</rosparam>
  </node>
</launch>
