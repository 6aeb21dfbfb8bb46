<!-- Everything on one machine: the simulator, the follower in /follower, the base station.
     The run ends by itself when the route is done; outputs go to output_dir. -->
<launch>
  <arg name="world" default="two_level_ramp"/>
  <arg name="world_file" default="$(find multilevel_mapping)/sim/worlds/$(arg world).yaml"/>
  <arg name="seed" default="1"/>
  <arg name="output_dir" default="$(find multilevel_mapping)/output/$(arg world)"/>
  <arg name="exit_when_done" default="true"/>

  <include file="$(find multilevel_mapping)/launch/sim.launch">
    <arg name="world_file" value="$(arg world_file)"/>
    <arg name="seed" value="$(arg seed)"/>
  </include>
  <include file="$(find multilevel_mapping)/launch/follower.launch">
    <arg name="robot" value="follower"/>
  </include>
  <include file="$(find multilevel_mapping)/launch/base_station.launch">
    <arg name="robots" value="[follower]"/>
    <arg name="output_dir" value="$(arg output_dir)"/>
    <arg name="exit_when_done" value="$(arg exit_when_done)"/>
  </include>
</launch>
