<!-- The simulator: owns /clock, drives the world's robots and publishes their sensors. -->
<launch>
  <arg name="world" default="two_level_ramp"/>
  <arg name="world_file" default="$(find multilevel_mapping)/sim/worlds/$(arg world).yaml"/>
  <arg name="seed" default="1"/>
  <arg name="lockstep" default="true"/>
  <arg name="config" default="$(find multilevel_mapping)/config/sim.yaml"/>
  <param name="/use_sim_time" value="true"/>
  <node pkg="multilevel_mapping" type="sim_node" name="sim" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <param name="world_file" value="$(arg world_file)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="lockstep" value="$(arg lockstep)"/>
  </node>
</launch>
