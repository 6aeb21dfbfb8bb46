<!-- The demo, recording what the simulator publishes for one robot into a bag that
     replay.launch plays back (and that looks like a real robot's log plus ground truth). -->
<launch>
  <arg name="world" default="two_level_ramp"/>
  <arg name="world_file" default="$(find multilevel_mapping)/sim/worlds/$(arg world).yaml"/>
  <arg name="seed" default="1"/>
  <arg name="robot" default="follower"/>
  <arg name="bag"/>
  <arg name="output_dir" default="$(find multilevel_mapping)/output/$(arg world)"/>
  <node pkg="rosbag" type="record" name="recorder" output="screen"
        args="-O $(arg bag) /sim/status /tf_static /$(arg robot)/scan /$(arg robot)/odom
              /$(arg robot)/imu /$(arg robot)/ground_truth /$(arg robot)/initial_pose"/>
  <include file="$(find multilevel_mapping)/launch/demo.launch">
    <arg name="world_file" value="$(arg world_file)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="output_dir" value="$(arg output_dir)"/>
    <!-- The bag starts at the first frame: a recorder that connects late would miss the start,
         and a replay would map from wherever the robot then was. -->
    <arg name="wait_for_nodes" value="[/recorder]"/>
  </include>
</launch>
